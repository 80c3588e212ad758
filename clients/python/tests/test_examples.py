"""Each example of clients/python/examples runs against a real daemon, with small inputs.

first_session.py and teach.py read the authors' data (kerr/ww3d, teacher/ww2d)
and skip without it; csv_tracks.py uses its own examples/poses.csv.
"""

import os
import subprocess
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [HERE, os.path.dirname(HERE)]

from daemon import Daemon, binary, shared_data  # noqa: E402
from verbd_client import Client  # noqa: E402

EXAMPLES = os.path.join(os.path.dirname(HERE), "examples")


class ExamplesTest(unittest.TestCase):
    def setUp(self):
        self.daemon = Daemon()
        self.client = Client(self.daemon.url)

    def tearDown(self):
        self.daemon.stop()

    def run_example(self, name, *args, **env):
        r = subprocess.run([sys.executable, os.path.join(EXAMPLES, name), *args], capture_output=True, text=True,
                           env=dict(os.environ, **env), timeout=120)
        self.assertEqual(r.returncode, 0, f"{name}: {r.stderr}")
        return r.stdout

    def test_first_session(self):
        data = shared_data()
        if not data:
            self.skipTest("no shared data (kerr/ww3d)")
        out = self.run_example("first_session.py", self.daemon.url, data)
        # Both verbs were trained before the classification (wait=30): both are ranked, approach first.
        lines = [line.split() for line in out.splitlines() if "distance" in line]
        self.assertEqual([w[0] for w in lines], ["approach", "push"])
        self.assertLess(float(lines[0][2]), float(lines[1][2]))
        self.assertEqual(len(self.client.list_demonstrations("push", page_size=500)), 25)

    def test_teach(self):
        data = shared_data()
        if not data:
            self.skipTest("no shared data (teacher/ww2d)")
        out = self.run_example("teach.py", "go", os.path.join(data, "teacher", "ww2d", "go.yaml"), self.daemon.url,
                               EPISODES="2", ITERATIONS="50", VERBD_BIN=binary())
        episodes = self.client.list_episodes("go")
        self.assertEqual(len(episodes), 2)
        self.assertTrue(all(e.status == "succeeded" and e.demonstration["label"] for e in episodes))
        self.assertIn("episodes: 2", out)
        teacher = [d for d in self.client.list_demonstrations("go") if d.source == "teacher"]
        self.assertEqual(len(teacher), 2)

    def test_csv_tracks(self):
        out = self.run_example("csv_tracks.py", os.path.join(EXAMPLES, "poses.csv"), "go", "--binding",
                               "agent=r2,place=dock", "--label", "success", "--url", self.daemon.url)
        [d] = self.client.list_demonstrations("go").items
        self.assertEqual((d.trace_format, d.label, d.binding), ("tracks", "success", {"agent": "r2", "place": "dock"}))
        trace = self.client.get_demonstration(d.id).trace["tracks"]
        self.assertEqual([o["className"] for o in trace["objects"]], ["agent", "obstacle"])
        self.assertEqual(len(trace["frames"]), 12)  # the 12 times of the file
        self.assertEqual(trace["frames"][-1][0]["x"], 4.6)
        self.assertIn("recognized in its own trace: [(", out)

    def test_csv_tracks_refuses_a_ragged_file(self):
        bad = os.path.join(self.daemon.dir, "bad.csv")
        with open(bad, "w") as f:
            f.write("time,object,x,y,heading\n0,r2,1,1,0\n0,dock,5,1,0\n1,r2,2,1,0\n")
        r = subprocess.run([sys.executable, os.path.join(EXAMPLES, "csv_tracks.py"), bad, "go", "--binding",
                            "agent=r2,place=dock", "--url", self.daemon.url], capture_output=True, text=True)
        self.assertEqual(r.returncode, 1)
        self.assertIn("time 1: the objects are ['r2'], not ['dock', 'r2']", r.stderr)
        self.assertEqual(len(self.client.list_demonstrations("go")), 0)


if __name__ == "__main__":
    unittest.main()
