"""A real `verbd serve` for the client's tests, on a free loopback port.

As tests/integration/daemon.h does in C++: --listen 127.0.0.1:0, the URL read
from the daemon's first stdout line, its own database in a temporary folder,
ready once /readyz answers 200. The binary comes from $VERBD_BINARY (ctest
sets it) or build/server/verbd. The daemon is killed when the test process
ends (PR_SET_PDEATHSIG), so an aborted run leaves none behind.
"""

import ctypes
import os
import re
import shutil
import signal
import subprocess
import tempfile
import threading
import time
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))


def binary():
    path = os.environ.get("VERBD_BINARY") or os.path.join(REPO, "build", "server", "verbd")
    if not os.access(path, os.X_OK):
        raise RuntimeError(f"no verbd binary at {path}: build it or set VERBD_BINARY")
    return path


def shared_data():
    """The authors' data folder ($VERBD_SHARED_DATA, else ../shared/data), or None."""
    path = os.environ.get("VERBD_SHARED_DATA") or os.path.join(os.path.dirname(REPO), "shared", "data")
    return path if os.path.isdir(path) else None


def _die_with_parent():
    libc = ctypes.CDLL("libc.so.6", use_errno=True)
    libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


class Daemon:
    def __init__(self, *extra):
        self.dir = tempfile.mkdtemp(prefix="verbd-pyclient-")
        cmd = [binary(), "serve", "--listen", "127.0.0.1:0", "--db", os.path.join(self.dir, "verbd.db"),
               "--log-level", "warn"]
        if "--http-threads" not in extra:
            cmd += ["--http-threads", "8"]
        cmd += list(extra)
        self.log = open(os.path.join(self.dir, "verbd.log"), "w")
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=self.log, text=True,
                                     preexec_fn=_die_with_parent)
        line = self.proc.stdout.readline()
        m = re.search(r"(http://127\.0\.0\.1:\d+)", line)
        if not m:
            self.stop()
            raise RuntimeError(f"verbd did not start: {line!r}")
        self.url = m.group(1)
        self.port = int(self.url.rsplit(":", 1)[1])
        # Keep draining stdout so the daemon never blocks on a full pipe.
        self._drain = threading.Thread(target=lambda: [None for _ in self.proc.stdout], daemon=True)
        self._drain.start()
        for _ in range(500):
            try:
                with urllib.request.urlopen(self.url + "/readyz", timeout=2) as r:
                    if r.status == 200:
                        return
            except OSError:
                time.sleep(0.01)
        self.stop()
        raise RuntimeError("verbd never became ready")

    def stop(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        if getattr(self, "_drain", None) is not None:
            self._drain.join(5)
        self.proc.stdout.close()
        self.log.close()
        shutil.rmtree(self.dir, ignore_errors=True)
