#!/usr/bin/env python3
"""The layering check: every #include of a layer points down, never up.

verbd's dependencies point one way (docs/architecture.md):

    server/ -> api/ -> server/jobs/ -> storage/ -> core/

This script scans every .h/.hpp/.cpp/.cc file under core/, storage/,
server/jobs/, api/ and server/ for #include lines and fails (exit 1) when a
file includes a folder its layer may not, printing `file:line: rule` for each
one. Quoted includes are resolved from the repository root ("core/qual/x.h")
or, failing that, from the including file's folder ("x.h"); a quoted include
that resolves to neither, and every <...> include, is a third-party or system
header, checked against the layer's list of forbidden libraries.

    check_layering.py [--root DIR]   check the tree at DIR (default: this repository)
    check_layering.py --self-test    check that violations in a temporary tree are caught

Python 3 standard library only; ctest runs both forms (label "layering").
"""

import argparse
import os
import re
import sys
import tempfile

# The project's layer folders, most specific first: server/jobs/ is its own
# layer inside server/.
LAYERS = ["server/jobs", "core", "storage", "api", "server"]

# What each layer may include of the project's layer folders.
ALLOWED_FOLDERS = {
    "core": {"core"},
    "storage": {"core", "storage"},
    "server/jobs": {"core", "storage", "server/jobs"},
    "api": {"core", "storage", "server/jobs", "api"},
    "server": {"core", "storage", "server/jobs", "api", "server"},
}

# Third-party headers a layer may not include, as (pattern on the header
# path, what it is). core/ is the method alone: no HTTP, SQL or logging;
# below api/ nothing speaks HTTP.
HTTP = (re.compile(r"^httplib\.h$"), "cpp-httplib")
SQL = (re.compile(r"^(sqlite3|libpq-fe)\.h$"), "SQL (SQLite, libpq)")
LOGGING = (re.compile(r"^spdlog/"), "spdlog")
FORBIDDEN_LIBRARIES = {
    "core": [HTTP, SQL, LOGGING],
    "storage": [HTTP],
    "server/jobs": [HTTP],
    "api": [],
    "server": [],
}

SOURCE_SUFFIXES = (".h", ".hpp", ".cpp", ".cc")
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def layer_of(path):
    """The layer of a repository-relative path with '/' separators, or None."""
    for layer in LAYERS:
        if path == layer or path.startswith(layer + "/"):
            return layer
    return None


def resolve(root, including_file, header):
    """The repository-relative path a quoted include names, or None when it is
    not a file of the repository (then it is a third-party header)."""
    candidates = [header, os.path.join(os.path.dirname(including_file), header)]
    for candidate in candidates:
        normal = os.path.normpath(candidate).replace(os.sep, "/")
        if normal.startswith("../"):
            continue
        if layer_of(normal) is not None and os.path.isfile(os.path.join(root, normal)):
            return normal
    # A root-relative include of a layer folder that does not exist (yet) still
    # names that layer: the rule is about folders, not files.
    normal = os.path.normpath(header).replace(os.sep, "/")
    if layer_of(normal) is not None:
        return normal
    return None


def source_files(root):
    """Every source file of the layer folders, repository-relative, sorted."""
    found = []
    for top in ("core", "storage", "api", "server"):
        base = os.path.join(root, top)
        for folder, dirs, files in os.walk(base):
            dirs.sort()
            for name in sorted(files):
                if name.endswith(SOURCE_SUFFIXES):
                    full = os.path.join(folder, name)
                    found.append(os.path.relpath(full, root).replace(os.sep, "/"))
    return found


def violations(root):
    """The list of (file, line, rule) where a layer includes what it may not."""
    problems = []
    for path in source_files(root):
        layer = layer_of(path)
        with open(os.path.join(root, path), encoding="utf-8", errors="replace") as f:
            for number, text in enumerate(f, start=1):
                match = INCLUDE.match(text)
                if not match:
                    continue
                delimiter, header = match.groups()
                target = resolve(root, path, header) if delimiter == '"' else None
                if target is not None:
                    target_layer = layer_of(target)
                    if target_layer not in ALLOWED_FOLDERS[layer]:
                        allowed = ", ".join(sorted(f + "/" for f in ALLOWED_FOLDERS[layer]))
                        problems.append((path, number,
                                         f"{layer}/ may not include {target_layer}/ "
                                         f"(\"{header}\"); it may include {allowed}"))
                    continue
                for pattern, library in FORBIDDEN_LIBRARIES[layer]:
                    if pattern.search(header):
                        closing = ">" if delimiter == "<" else '"'
                        problems.append((path, number,
                                         f"{layer}/ may not include {library} "
                                         f"({delimiter}{header}{closing})"))
    return problems


def check(root):
    problems = violations(root)
    for path, number, rule in problems:
        print(f"{path}:{number}: {rule}")
    if problems:
        print(f"layering: {len(problems)} include(s) break the layering "
              f"(server/ -> api/ -> server/jobs/ -> storage/ -> core/)", file=sys.stderr)
        return 1
    print(f"layering: {len(source_files(root))} files, every include points down")
    return 0


def self_test():
    """Builds a small tree with one violation per rule and one clean file of
    each layer, and checks that exactly the violations are reported."""
    files = {
        # allowed
        "core/qual/a.h": '#include <vector>\n#include "core/qual/b.h"\n',
        "core/qual/b.h": '#include "a.h"\n#include <nlohmann/json.hpp>\n',
        "storage/s.cpp": '#include "core/qual/a.h"\n#include <sqlite3.h>\n#include <spdlog/spdlog.h>\n',
        "server/jobs/j.cpp": '#include "storage/s.h"\n#include "core/qual/a.h"\n#include "server/jobs/q.h"\n',
        "api/r.cpp": '#include "server/jobs/q.h"\n#include "storage/s.h"\n#include <httplib.h>\n',
        "server/main.cpp": '#include "api/api.h"\n#include "server/jobs/q.h"\n#include <spdlog/spdlog.h>\n',
        # violations, with the line each is on
        "core/learn/bad.cpp": '#include "core/qual/a.h"\n#include "storage/store.h"\n'
                              '#include <httplib.h>\n#include <sqlite3.h>\n#include <spdlog/spdlog.h>\n'
                              '  #  include "api/problem.h"\n',
        "storage/bad.cpp": '#include "api/problem.h"\n#include <httplib.h>\n#include "server/jobs/q.h"\n',
        "server/jobs/bad.cpp": '#include "api/api.h"\n#include <httplib.h>\n#include "server/serve_config.h"\n',
        "api/bad.cpp": '#include "server/serve_config.h"\n',
        "api/bad_relative.cpp": '#include "../server/serve_config.h"\n',
        "server/serve_config.h": "",
    }
    expected = {
        ("core/learn/bad.cpp", 2), ("core/learn/bad.cpp", 3), ("core/learn/bad.cpp", 4),
        ("core/learn/bad.cpp", 5), ("core/learn/bad.cpp", 6),
        ("storage/bad.cpp", 1), ("storage/bad.cpp", 2), ("storage/bad.cpp", 3),
        ("server/jobs/bad.cpp", 1), ("server/jobs/bad.cpp", 2), ("server/jobs/bad.cpp", 3),
        ("api/bad.cpp", 1), ("api/bad_relative.cpp", 1),
    }
    with tempfile.TemporaryDirectory() as root:
        for path, text in files.items():
            full = os.path.join(root, path)
            os.makedirs(os.path.dirname(full), exist_ok=True)
            with open(full, "w", encoding="utf-8") as f:
                f.write(text)
        found = {(path, number) for path, number, _ in violations(root)}
        failed = False
        for missed in sorted(expected - found):
            print(f"self-test: violation not reported: {missed[0]}:{missed[1]}")
            failed = True
        for extra in sorted(found - expected):
            print(f"self-test: allowed include reported: {extra[0]}:{extra[1]}")
            failed = True
        if check(root) != 1:
            print("self-test: a tree with violations did not exit 1")
            failed = True
        for path in [p for p in files if "bad" in p]:
            os.remove(os.path.join(root, path))
        if check(root) != 0:
            print("self-test: a clean tree did not exit 0")
            failed = True
    if failed:
        return 1
    print("self-test: every rule caught its violation, the clean tree passed")
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."),
                        help="repository root to check (default: this repository)")
    parser.add_argument("--self-test", action="store_true",
                        help="check the checker on a temporary tree with violations")
    args = parser.parse_args()
    if args.self_test:
        return self_test()
    return check(os.path.abspath(args.root))


if __name__ == "__main__":
    sys.exit(main())
