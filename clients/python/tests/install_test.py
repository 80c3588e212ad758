"""`pip install clients/python` works offline: into a fresh venv, with pip's index
turned off (--no-index) and any network access it might try pointed at a closed
port; the package then imports from the venv, not from the source tree, which
the install leaves untouched; and it uninstalls cleanly.

    python3 clients/python/tests/install_test.py
"""

import os
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(HERE)


def tree(root):
    out = set()
    for folder, dirs, files in os.walk(root):
        dirs[:] = [d for d in dirs if d != "__pycache__"]
        out.update(os.path.relpath(os.path.join(folder, f), root) for f in files)
    return out


class OfflineInstallTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="verbd-pyclient-venv-")
        self.venv = os.path.join(self.dir, "venv")
        self.python = os.path.join(self.venv, "bin", "python")
        # No network and no other package source for pip: no index, no find-links folder, no
        # config file of the user's or the machine's, proxies on a closed port.
        env = {k: v for k, v in os.environ.items() if not k.upper().startswith("PIP_")}
        self.env = dict(env, PIP_NO_INDEX="1", PIP_CONFIG_FILE=os.devnull, PIP_DISABLE_PIP_VERSION_CHECK="1",
                        http_proxy="http://127.0.0.1:9", https_proxy="http://127.0.0.1:9",
                        HTTP_PROXY="http://127.0.0.1:9", HTTPS_PROXY="http://127.0.0.1:9", PYTHONPATH="")

    def tearDown(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def run_ok(self, *cmd):
        r = subprocess.run(cmd, capture_output=True, text=True, env=self.env, cwd=self.dir, timeout=120)
        self.assertEqual(r.returncode, 0, f"{' '.join(cmd)}:\n{r.stdout}\n{r.stderr}")
        return r.stdout

    def test_install_offline_into_a_venv(self):
        before = tree(SOURCE)
        self.run_ok(sys.executable, "-m", "venv", self.venv)
        # The command of the README, plus --no-index and --no-cache-dir.
        self.run_ok(self.python, "-m", "pip", "install", "--no-index", "--no-cache-dir", SOURCE)
        out = self.run_ok(self.python, "-c", "import verbd_client, sys; "
                          "print(verbd_client.__file__); print(verbd_client.Client.__name__, verbd_client.__version__)")
        path, names = out.splitlines()
        self.assertTrue(path.startswith(os.path.join(self.venv, "lib")), path)
        self.assertEqual(names, "Client 0.1.0")
        installed = tree(os.path.dirname(path))
        self.assertEqual({f for f in installed if f.endswith(".py")},
                         {f for f in tree(os.path.join(SOURCE, "verbd_client")) if f.endswith(".py")})
        self.assertIn("Version: 0.1.0", self.run_ok(self.python, "-m", "pip", "show", "verbd-client"))
        self.assertEqual(tree(SOURCE), before, "the install wrote into the source tree")
        self.run_ok(self.python, "-m", "pip", "uninstall", "-y", "verbd-client")
        self.assertFalse(os.path.exists(os.path.dirname(path)), "uninstall left the package behind")


if __name__ == "__main__":
    unittest.main()
