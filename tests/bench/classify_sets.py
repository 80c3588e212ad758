#!/usr/bin/env python3
"""10-fold classify-cv of every data set under each candidate option set.

Runs `verbd classify-cv --data SET --json [OPTIONS]` (seed 1, both methods)
for every Kerr set in DATA/kerr plus `generated` and `generated-long`, once per
candidate, each run limited to --limit seconds (a run that does not finish
ranks last on its set). Prints one table row per set and candidate (accuracy
± sd and seconds per method, wall time, peak RSS) and, per method, each
candidate's rank on each set (1 = best accuracy; ties share the mean rank)
and its mean rank.

  tests/bench/classify_sets.py --verbd build/server/verbd --data ../shared/data \
      --candidate default= --candidate partners-10=--partners,10
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import time


def run(verbd, data, extra, limit):
    cmd = [verbd, "classify-cv", "--data", data, "--json"] + extra
    start = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        out, _ = proc.communicate(timeout=limit)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        return None, time.monotonic() - start, None
    wall = time.monotonic() - start
    # Peak RSS of the children reaped so far: runs are sequential, so the
    # largest one up to now (reported only when it grew).
    rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    if proc.returncode != 0:
        return None, wall, rss
    return json.loads(out), wall, rss


def ranks(values):
    """Rank 1 for the largest value; None (did not finish) ranks last; ties share."""
    order = sorted(range(len(values)), key=lambda i: -1 if values[i] is None else -values[i])
    out = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            out[order[k]] = (i + j) / 2 + 1
        i = j + 1
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--verbd", default="build/server/verbd")
    ap.add_argument("--data", default="../shared/data")
    ap.add_argument("--limit", type=float, default=600)
    ap.add_argument("--candidate", action="append", required=True,
                    help="NAME=comma-separated extra arguments (empty for the defaults)")
    ap.add_argument("--sets", default="", help="comma-separated subset of the sets")
    args = ap.parse_args()
    cands = []
    for c in args.candidate:
        name, _, extra = c.partition("=")
        cands.append((name, [x for x in extra.split(",") if x]))
    kerr = os.path.join(args.data, "kerr")
    sets = [(s, os.path.join(kerr, s)) for s in sorted(os.listdir(kerr))]
    sets += [("generated", "generated"), ("generated-long", "generated-long")]
    if args.sets:
        keep = args.sets.split(",")
        sets = [s for s in sets if s[0] in keep]
    methods = ["signature", "knn"]
    acc = {}
    print("| set | candidate | signature | knn | wall s | peak RSS MB so far |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, path in sets:
        for cname, extra in cands:
            report, wall, rss = run(args.verbd, path, extra, args.limit)
            cells = []
            for m in methods:
                if report is None:
                    acc[(name, cname, m)] = None
                    cells.append("did not finish" if wall >= args.limit else "failed")
                else:
                    r = report["methods"][m]
                    acc[(name, cname, m)] = r["accuracy"]
                    cells.append(f"{100 * r['accuracy']:.2f} ± {100 * r['std']:.2f} % ({r['seconds']:.1f} s)")
            rss_text = "" if rss is None else f"{rss:.0f}"
            print(f"| {name} | {cname} | {cells[0]} | {cells[1]} | {wall:.1f} | {rss_text} |", flush=True)
    for m in methods:
        print(f"\nranks, {m}:")
        total = {c: 0.0 for c, _ in cands}
        for name, _ in sets:
            r = ranks([acc[(name, c, m)] for c, _ in cands])
            for (c, _), x in zip(cands, r):
                total[c] += x
            print(f"  {name}: " + ", ".join(f"{c} {x:g}" for (c, _), x in zip(cands, r)))
        print("  mean rank: " + ", ".join(f"{c} {total[c] / len(sets):.2f}" for c, _ in cands))
    return 0


if __name__ == "__main__":
    sys.exit(main())
