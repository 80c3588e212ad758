#!/usr/bin/env python3
"""The README's first session with verbd_client (as clients/curl/first-session.sh):
create two verbs, import the authors' ww3d class files for them (every episode a
success demonstration, the object wubble bound to the role agent), classify an
approach episode.

    python3 clients/python/examples/first_session.py [URL] [DATA]

URL defaults to $VERBD_URL or http://127.0.0.1:8080, DATA to ../shared/data;
$VERBD_KEY is sent as the API key when set.
"""

import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))  # run from a clone too
from verbd_client import Client, ProblemError  # noqa: E402


def main():
    url = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("VERBD_URL", "http://127.0.0.1:8080")
    data = os.path.join(sys.argv[2] if len(sys.argv) > 2 else "../shared/data", "kerr", "ww3d")
    c = Client(url, os.environ.get("VERBD_KEY"))
    for verb in ("approach", "push"):
        try:
            c.create_verb(verb, ["agent"])
            print(f"created {verb}")
        except ProblemError as e:
            if e.status != 409:
                raise
            print(f"{verb} exists")
        with open(os.path.join(data, f"{verb}.lisp"), "rb") as f:
            imp = c.import_lisp(verb, f, binding={"agent": "wubble"}, label="success", wait=30)
        print(f"imported {imp.imported} {verb} demonstrations (models include them: {not imp.training.pending})")
    here = os.path.dirname(os.path.abspath(__file__))
    with open(os.path.join(here, "..", "..", "curl", "approach-episode.json")) as f:
        episode = json.load(f)
    result = c.classify(episode["trace"], binding=episode.get("binding"))
    print(f"classify an approach episode ({result.sequence_length} tokens):")
    for r in result.ranking:
        print(f"  {r.verb:10s} distance {r.distance:.3f} (model version {r.model_version})")


if __name__ == "__main__":
    try:
        main()
    except ProblemError as e:
        sys.exit(f"first_session.py: {e}")
