"""A PEP 517 build backend for verbd_client using only the standard library.

pip builds a package in an isolated environment into which it first installs
the backend named in pyproject.toml; with setuptools that means a download
from PyPI, which fails offline. This backend needs no download: it zips the
``verbd_client`` package into a wheel (PEP 427) with its metadata, which is all
a pure-Python package without compiled parts needs. Name, version and summary
are read from pyproject.toml (``tomllib``, Python 3.11+; a small line reader
before that).
"""

import base64
import hashlib
import io
import os
import re
import tarfile
import zipfile

_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_PACKAGE = "verbd_client"


def _project():
    path = os.path.join(_ROOT, "pyproject.toml")
    try:
        import tomllib

        with open(path, "rb") as f:
            return tomllib.load(f)["project"]
    except ImportError:  # Python < 3.11: the three plain string keys of [project]
        project, section = {}, None
        with open(path, encoding="utf-8") as f:
            for line in f:
                line = line.strip()
                if line.startswith("["):
                    section = line
                m = re.match(r'^(\w[\w-]*)\s*=\s*"(.*)"$', line)
                if section == "[project]" and m:
                    project[m.group(1)] = m.group(2)
        return project


def _dist_name(project):
    return re.sub(r"[-_.]+", "_", project["name"]).lower()


def _metadata(project):
    lines = ["Metadata-Version: 2.1", f"Name: {project['name']}", f"Version: {project['version']}"]
    if project.get("description"):
        lines.append(f"Summary: {project['description']}")
    if project.get("requires-python"):
        lines.append(f"Requires-Python: {project['requires-python']}")
    return "\n".join(lines) + "\n"


def _package_files():
    """(archive name, path) of every .py file of the package, sorted."""
    out = []
    base = os.path.join(_ROOT, _PACKAGE)
    for folder, dirs, files in os.walk(base):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for name in sorted(files):
            if name.endswith(".py"):
                path = os.path.join(folder, name)
                out.append((os.path.relpath(path, _ROOT).replace(os.sep, "/"), path))
    return out


def _record_line(name, data):
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    return f"{name},sha256={digest},{len(data)}"


def _dist_info(project):
    dist_info = f"{_dist_name(project)}-{project['version']}.dist-info"
    wheel = "Wheel-Version: 1.0\nGenerator: verbd_build\nRoot-Is-Purelib: true\nTag: py3-none-any\n"
    return dist_info, {"METADATA": _metadata(project).encode(), "WHEEL": wheel.encode()}


def _write_wheel(wheel_directory, entries):
    """entries: (archive name, bytes); the dist-info's RECORD is added last."""
    project = _project()
    dist_info, meta = _dist_info(project)
    entries = list(entries) + [(f"{dist_info}/{k}", v) for k, v in meta.items()]
    filename = f"{_dist_name(project)}-{project['version']}-py3-none-any.whl"
    record = [_record_line(n, d) for n, d in entries] + [f"{dist_info}/RECORD,,"]
    with zipfile.ZipFile(os.path.join(wheel_directory, filename), "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries:
            z.writestr(zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0)), data, zipfile.ZIP_DEFLATED)
        z.writestr(f"{dist_info}/RECORD", "\n".join(record) + "\n")
    return filename


# PEP 517 hooks.

def get_requires_for_build_wheel(config_settings=None):
    return []


def get_requires_for_build_sdist(config_settings=None):
    return []


def get_requires_for_build_editable(config_settings=None):
    return []


def prepare_metadata_for_build_wheel(metadata_directory, config_settings=None):
    dist_info, meta = _dist_info(_project())
    os.makedirs(os.path.join(metadata_directory, dist_info), exist_ok=True)
    for name, data in meta.items():
        with open(os.path.join(metadata_directory, dist_info, name), "wb") as f:
            f.write(data)
    return dist_info


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    entries = []
    for name, path in _package_files():
        with open(path, "rb") as f:
            entries.append((name, f.read()))
    return _write_wheel(wheel_directory, entries)


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    # PEP 660: a .pth file that puts this folder on sys.path.
    return _write_wheel(wheel_directory, [(f"{_PACKAGE}.pth", (_ROOT + "\n").encode())])


def build_sdist(sdist_directory, config_settings=None):
    project = _project()
    base = f"{_dist_name(project)}-{project['version']}"
    filename = f"{base}.tar.gz"
    paths = ["pyproject.toml", "build_backend/verbd_build.py"] + [n for n, _ in _package_files()]
    with tarfile.open(os.path.join(sdist_directory, filename), "w:gz", format=tarfile.PAX_FORMAT) as t:
        for rel in paths:
            t.add(os.path.join(_ROOT, rel), arcname=f"{base}/{rel}")
        pkg_info = _metadata(project).encode()
        info = tarfile.TarInfo(f"{base}/PKG-INFO")
        info.size = len(pkg_info)
        t.addfile(info, io.BytesIO(pkg_info))
    return filename
