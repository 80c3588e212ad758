#!/usr/bin/env python3
"""One learning trajectory of the paper's teaching protocol over HTTP, with
verbd_client (clients/curl/teach.sh in Python):

    python3 clients/python/examples/teach.py VERB SCENARIOS.yaml [URL]

For each scenario of the file, in a seeded random order: the robot performs
VERB with the model learned so far (an episode, the first time on an empty
model; wait() follows its events), the server's validator labels the robot's
trace (success: a positive example, violation: a negative one, neither: not
used), and the teacher posts its own demonstration of the scenario (the
scripted teacher of `verbd simulate --teacher --demonstration`). The label and
the upload wait until the verb's models include them, so the next episode
plans with them. At the end it prints the episodes as the server lists them.

VERB is a WW2D verb (go, go_via, follow, intercept, avoid, meet). Environment:
VERBD_URL, VERBD_KEY (a write key), VERBD_BIN (the verbd binary for the
teacher's demonstrations; default verbd on PATH, else build/server/verbd),
SEED (1), ITERATIONS (500), PLANNER (uct), EPISODES (every scenario).
"""

import json
import os
import random
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))  # run from a clone too
from verbd_client import Client, ProblemError  # noqa: E402

ROLES = {"go": ["agent", "place"], "go_via": ["agent", "waypoint", "place"], "follow": ["agent", "leader", "place"],
         "intercept": ["agent", "enemy", "place"], "avoid": ["agent", "enemy", "place"], "meet": ["agent", "other", "place"]}


def main():
    if len(sys.argv) < 3:
        sys.exit("usage: teach.py VERB SCENARIOS.yaml [URL]")
    verb, path = sys.argv[1], sys.argv[2]
    url = sys.argv[3] if len(sys.argv) > 3 else os.environ.get("VERBD_URL", "http://127.0.0.1:8080")
    if verb not in ROLES:
        sys.exit(f"teach.py: '{verb}' is not a WW2D verb ({', '.join(ROLES)}): the server has no validator for it")
    seed = int(os.environ.get("SEED", "1"))
    iterations = int(os.environ.get("ITERATIONS", "500"))
    planner = os.environ.get("PLANNER", "uct")
    binary = os.environ.get("VERBD_BIN") or shutil.which("verbd") or os.path.join(HERE, "..", "..", "..", "build",
                                                                                  "server", "verbd")
    if not os.access(binary, os.X_OK):
        sys.exit(f"teach.py: no verbd binary at {binary}: set VERBD_BIN (it writes the teacher's demonstrations)")
    c = Client(url, os.environ.get("VERBD_KEY"))

    try:
        c.get_verb(verb)
    except ProblemError as e:
        if e.status != 404:
            raise
        c.create_verb(verb, ROLES[verb])
    with open(path, encoding="utf-8") as f:
        scenarios = c.create_scenarios(yaml=f.read(), verb=verb)
    print(f"scenario set {scenarios.id}: {scenarios.count} scenarios of {path}")

    order = list(range(scenarios.count))
    random.Random(seed).shuffle(order)
    limit = int(os.environ.get("EPISODES", str(scenarios.count)))
    for k, index in enumerate(order[:limit], 1):
        # (1) The robot performs the verb with its current model.
        job = c.create_episode(verb, scenarios.id, index, planner=planner, iterations=iterations, seed=seed)
        done = c.wait(job)
        if done.status != "succeeded":
            sys.exit(f"episode {k}: scenario {index}: the robot's execution {done.id} {done.status}: {done.error or ''}")
        # (2) The validator labels the robot's trace, now a robot demonstration.
        label = c.auto_label(done.demonstration, wait=30).label
        # (3) The teacher's own demonstration of the same scenario.
        out = subprocess.run([binary, "simulate", "--scenarios", path, "--index", str(index), "--teacher", "--verb",
                              verb, "--demonstration", "--scenario-ref", f"scenarios/{scenarios.id}#{index}"],
                             check=True, capture_output=True, text=True).stdout
        teacher = json.loads(out)
        if teacher.get("label") == "success":
            d = c.upload_demonstration(verb, teacher["trace"], label="success", source="teacher",
                                       binding=teacher.get("binding"), scenario=teacher.get("scenario"), wait=30)
            taught = f"teacher demonstration {d.id}"
        else:
            taught = "the teacher's demonstration is not a success here: not posted"
        print(f"episode {k:2d}  scenario {index:2d}  robot: {str(label):9s} "
              f"({done.planning_seconds or 0:.2f} s planning)  {taught}")

    # The learning curve as the server keeps it.
    episodes = list(Client.iter_all(c.list_episodes, verb, page_size=500))
    print(f"episodes: {len(episodes)}, robot successes: {sum(e.label == 'success' for e in episodes)}")
    for i, e in enumerate(episodes, 1):
        demo = e.demonstration or {}
        print(f"  {i}\t{e.label}\texecution {e.id}\tdemonstration {demo.get('id')} ({demo.get('label')})")


if __name__ == "__main__":
    try:
        main()
    except ProblemError as e:
        sys.exit(f"teach.py: {e}")
