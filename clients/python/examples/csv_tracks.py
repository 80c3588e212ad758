#!/usr/bin/env python3
"""Turns a CSV of recorded poses into a `tracks` demonstration and uploads it.

    python3 clients/python/examples/csv_tracks.py POSES.csv VERB --binding agent=r2,place=dock \\
        [--agents r2] [--label success] [--url URL]

The CSV has a header row naming the columns time, object, x, y and heading
(any order; more columns are ignored): one row per object and time, in
metres and radians (heading 0 along +x). Rows are grouped into frames by
time, in the order the times come (the file must be sorted by time); each
frame needs one pose of every object, which is the set of objects of the
first frame, in their order there. The objects named by --agents are
`agent`s (radius 0.25 m), the others `obstacle`s (0.5 m).

The frames are streamed as NDJSON as the file is read (upload_demonstration_ndjson),
so a recording of any length (up to the daemon's 100 000 frames) is never held in
memory. The verb is created with the binding's roles when it does not exist.
"""

import argparse
import csv
import itertools
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))  # run from a clone too
from verbd_client import Client, ProblemError  # noqa: E402


class CsvError(Exception):
    pass


def read_frames(f):
    """(object names, an iterator of frames) of a poses CSV; a frame is one {x, y, heading} per object."""
    rows = csv.DictReader(f)
    missing = {"time", "object", "x", "y", "heading"} - set(rows.fieldnames or [])
    if missing:
        raise CsvError(f"the header lacks the columns {', '.join(sorted(missing))}")

    def pose(row):
        try:
            return {"x": float(row["x"]), "y": float(row["y"]), "heading": float(row["heading"] or 0)}
        except ValueError as e:
            raise CsvError(f"line {rows.line_num}: {e}") from None

    groups = itertools.groupby(rows, key=lambda row: row["time"])
    try:
        first_time, first = next(groups)
    except StopIteration:
        raise CsvError("no rows") from None
    first = list(first)
    names = [row["object"] for row in first]
    if len(set(names)) != len(names):
        raise CsvError(f"time {first_time}: an object appears twice")

    def frames():
        yield [pose(row) for row in first]
        for time, group in groups:
            by_name = {row["object"]: pose(row) for row in group}
            if set(by_name) != set(names):
                raise CsvError(f"time {time}: the objects are {sorted(by_name)}, not {sorted(names)}")
            yield [by_name[n] for n in names]

    return names, frames()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("csv")
    ap.add_argument("verb")
    ap.add_argument("--binding", required=True, help="role=object,… (the verb's roles, in order)")
    ap.add_argument("--agents", default="", help="objects that are agents, comma-separated (default: the first role's)")
    ap.add_argument("--label", choices=["success", "violation", "neither"])
    ap.add_argument("--url", default=os.environ.get("VERBD_URL", "http://127.0.0.1:8080"))
    args = ap.parse_args()
    binding = dict(pair.split("=", 1) for pair in args.binding.split(","))
    agents = set(filter(None, args.agents.split(","))) or {next(iter(binding.values()))}
    c = Client(args.url, os.environ.get("VERBD_KEY"))
    try:
        c.get_verb(args.verb)
    except ProblemError as e:
        if e.status != 404:
            raise
        c.create_verb(args.verb, list(binding))
    with open(args.csv, newline="", encoding="utf-8") as f:
        names, frames = read_frames(f)
        objects = [{"name": n, "className": "agent" if n in agents else "obstacle"} for n in names]
        d = c.upload_demonstration_ndjson(args.verb, "tracks", frames, objects=objects, binding=binding,
                                          label=args.label, source="teacher", wait=30 if args.label else None)
    print(f"demonstration {d.id} of {args.verb}: {d.steps} steps, {d.fluents} fluents, label {d.label}")
    if args.label == "success":
        r = c.recognize(c.get_demonstration(d.id).trace, verbs=[args.verb], binding=binding)
        print(f"recognized in its own trace: {[(o.start, o.end) for o in r.occurrences]}")


if __name__ == "__main__":
    try:
        main()
    except (CsvError, ProblemError) as e:
        sys.exit(f"csv_tracks.py: {e}")
