#!/usr/bin/env python3
"""Execution jobs per minute through one `verbd serve --workers 0` API
process and K `verbd worker` processes on one PostgreSQL database (issue #20).

For each K in --workers-processes (e.g. 1,2): a fresh database on the
cluster --cluster names (a libpq URI of its `postgres` database; psql creates
the database), the API process, K workers of --threads simulator threads
each, then --jobs teaching episodes of go on one obstacle-free scenario
(planning from an empty model: no training) posted at once; the clock runs
from the first POST to the last job's end. With --kill-after N the first
worker is SIGKILLed once N jobs ended (it is mid-job) and a new one started:
its jobs wait for their lease (10 s) and run again. Prints per K: jobs, wall
seconds, jobs per minute, the CPU seconds of the worker processes
(user+sys, from /proc), the jobs run more than once, and whether every job
ended once (succeeded, one robot demonstration each, none other stored).

    python3 tests/bench/workers_throughput.py --verbd build/server/verbd \\
        --cluster postgresql://verbd@127.0.0.1:55403/postgres --jobs 60 --workers-processes 1,2

Standard library only.
"""
import argparse
import datetime
import json
import os
import random
import signal
import subprocess
import sys
import time
import urllib.request

SCENARIO = """---
start:
  - name: person
    className: agent
    attributes: {x: 50, y: 50, heading: 0, vx: 0, vy: 0, vtheta: 0, shape-type: circle, radius: 0.25}
  - name: place
    className: obstacle
    attributes: {x: 52, y: 50, heading: 0, vx: 0, vy: 0, vtheta: 0, shape-type: circle, radius: 0.5}
actions: [person 1000, person 1000]
"""


def call(url, method, path, body=None, content_type="application/json"):
    data = None
    headers = {}
    if body is not None:
        data = body.encode() if isinstance(body, str) else json.dumps(body).encode()
        headers["Content-Type"] = content_type
    req = urllib.request.Request(url + path, data=data, method=method, headers=headers)
    try:
        with urllib.request.urlopen(req, timeout=60) as res:
            return res.status, json.loads(res.read() or b"null")
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"null")


def start(args, marker):
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    line = p.stdout.readline()
    at = line.find(marker)
    if at < 0:
        p.kill()
        raise SystemExit("could not start: " + " ".join(args) + ": " + line)
    return p, int(line[at + len(marker):].split()[0].strip().rstrip("/"))


def cpu_seconds(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    ticks = os.sysconf("SC_CLK_TCK")
    return (int(fields[11]) + int(fields[12])) / ticks  # utime + stime


def fresh_database(cluster, tag):
    """A new, empty database on the cluster (`cluster`: the URI of its postgres database, TCP or
    ?host= socket form); its URI."""
    name = f"bench_{tag}_{os.getpid()}_{random.randrange(10**6)}"
    subprocess.run(["psql", cluster, "-q", "-c", f"CREATE DATABASE {name}"], check=True)
    base, sep, query = cluster.partition("?")
    return base.rsplit("/", 1)[0] + "/" + name + sep + query


def seconds(stamp):
    return datetime.datetime.fromisoformat(stamp).timestamp()


def queue_overhead(outcomes):
    """Per job, from the stored records: planning_seconds (what the planner reported), the rest of
    started_at → finished_at (simulation, events, the outcome's write), and — meaningful with one
    worker thread — the gap from one job's finished_at to the next one's started_at (its claim)."""
    jobs = sorted((seconds(j["started_at"]), seconds(j["finished_at"]), j.get("planning_seconds") or 0.0)
                  for j in outcomes.values() if j.get("started_at") and j.get("finished_at"))
    if not jobs:
        return {}
    n = len(jobs)
    gaps = [b[0] - a[1] for a, b in zip(jobs, jobs[1:])]
    return {"planning_s_per_job": round(sum(p for _, _, p in jobs) / n, 4),
            "in_job_rest_s": round(sum(f - s - p for s, f, p in jobs) / n, 4),
            "gap_s_median": round(sorted(gaps)[len(gaps) // 2], 4) if gaps else None}


def run(opts, k):
    db = fresh_database(opts.cluster, f"workers_{k}")
    api, port = start([opts.verbd, "serve", "--db", db, "--listen", "127.0.0.1:0", "--workers", "0",
                       "--execution-queue", str(opts.jobs + 10), "--log-level", "error"], "http://127.0.0.1:")
    url = f"http://127.0.0.1:{port}"
    workers = []
    try:
        assert call(url, "POST", "/v1/verbs", {"name": "go", "roles": ["agent", "place"]})[0] == 201
        status, s = call(url, "POST", "/v1/scenarios?verb=go&name=bench", SCENARIO, "application/yaml")
        assert status == 201, s
        for _ in range(k):
            workers.append(start([opts.verbd, "worker", "--db", db, "--listen", "127.0.0.1:0", "--workers",
                                  str(opts.threads), "--log-level", "error"], "http://127.0.0.1:")[0])
        cpu0 = sum(cpu_seconds(w.pid) for w in workers)
        t0 = time.monotonic()
        ids = []
        for _ in range(opts.jobs):
            status, j = call(url, "POST", "/v1/verbs/go/episodes",
                             {"scenario": s["id"], "index": 0, "max_actions": opts.max_actions,
                              "iterations": opts.iterations})
            assert status == 202, j
            ids.append(j["id"])
        outcomes = {}
        killed = None
        while len(outcomes) < len(ids):
            if opts.kill_after and killed is None and len(outcomes) >= opts.kill_after:
                # SIGKILL the first worker (mid-job: it always has one here) and start a replacement.
                killed = workers[0]
                killed.kill()
                killed.wait()
                workers[0] = start([opts.verbd, "worker", "--db", db, "--listen", "127.0.0.1:0", "--workers",
                                    str(opts.threads), "--log-level", "error"], "http://127.0.0.1:")[0]
            time.sleep(0.2)  # one listing per poll: the bench must not load the API and the database itself
            token = None
            while True:
                _, page = call(url, "GET", "/v1/executions?verb=go&page_size=100" +
                               (f"&page_token={token}" if token else ""))
                for j in page["executions"]:
                    if j["status"] in ("succeeded", "failed", "cancelled"):
                        outcomes[j["id"]] = j
                token = page.get("next_page_token")
                if not token:
                    break
        wall = time.monotonic() - t0
        cpu = sum(cpu_seconds(w.pid) for w in workers) - cpu0  # a killed worker's CPU is not counted
        _, verb = call(url, "GET", "/v1/verbs/go")
        demos = {j["demonstration"] for j in outcomes.values()}
        # Once: every job succeeded with one robot demonstration of its own, and the verb has no other.
        once = (all(j["status"] == "succeeded" for j in outcomes.values()) and len(demos) == len(ids)
                and None not in demos and verb["demonstrations"] == len(ids))
        out = {"worker_processes": k, "threads_each": opts.threads, "jobs": opts.jobs, "wall_s": round(wall, 2),
               "jobs_per_minute": round(60 * opts.jobs / wall, 1), "worker_cpu_s": round(cpu, 2),
               "cpu_s_per_job": round(cpu / opts.jobs, 3), "every_job_once": once,
               "retried": sum(1 for j in outcomes.values() if j["attempts"] > 1)}
        out.update(queue_overhead(outcomes))
        if opts.kill_after:
            out["killed_after"] = opts.kill_after
        return out
    finally:
        for w in workers:
            w.send_signal(signal.SIGTERM)
            w.wait()
        api.send_signal(signal.SIGTERM)
        api.wait()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--verbd", required=True)
    ap.add_argument("--cluster", required=True, help="libpq URI of the cluster's postgres database")
    ap.add_argument("--jobs", type=int, default=60)
    ap.add_argument("--workers-processes", default="1,2")
    ap.add_argument("--threads", type=int, default=1, help="simulator threads per worker process")
    ap.add_argument("--max-actions", type=int, default=12)
    ap.add_argument("--iterations", type=int, default=150)
    ap.add_argument("--kill-after", type=int, default=0,
                    help="SIGKILL the first worker once this many jobs ended, and start another (0: never)")
    opts = ap.parse_args()
    for k in [int(x) for x in opts.workers_processes.split(",")]:
        print(json.dumps(run(opts, k)), flush=True)


if __name__ == "__main__":
    sys.exit(main())
