#!/usr/bin/env python3
"""Scale-out benchmarks on PostgreSQL (issue #20): execution jobs per minute with 1, 2 and 3
`verbd worker` processes and the queue's per-job overhead, classify throughput through one and two
`verbd serve` replicas, and the write-path table of docs/results.md rerun on PostgreSQL.

A throwaway cluster is started with tests/support/pg_cluster.sh (a Unix socket in a temporary
folder; stopped and removed at the end, whatever happened), each part on a fresh database.

Rules fixed before any figure:
- (a) `tests/bench/workers_throughput.py`'s run, unchanged: one `serve --workers 0`, K worker
  processes of one simulator thread each, --jobs episodes of go (12 actions x 150 UCT iterations) on
  one open scenario posted at once; the clock runs from the first POST to the last job's end. The
  queue's overhead per job, from the stored records: started_at -> finished_at minus the
  planning_seconds the job reports, and (one worker, one thread: the jobs run back to back) the
  median gap from one job's finished_at to the next one's started_at — the claim.
- (b) verbs approach and push (the 25 + 25 Kerr ww3d episodes, imported through the first replica,
  `wait=30s`), then --clients threads, each with its own keep-alive connection, POST /v1/classify with
  clients/curl/approach-episode.json for --seconds; with two replicas client i talks to replica i % 2.
  Every answer must rank approach first with the model_version the first replica reported.
  requests/s, p50/p99 latency, the serve processes' CPU (user+sys) per request.
- (c) `tests/bench/training_scale.py --mode table --db-cluster …` (the write-path issue's table) and
  `--ns 10,100,1000 --latency-samples 100 --burst-seconds 3` (the WW2D table, to 10^3), as printed by it.
The machine (2 cores) is shared: the load average is printed beside each part and the figures are
those of that load. Standard library only.

    python3 tests/bench/scale_out.py --verbd build/server/verbd [--parts a,b,c] [--jobs 60] [--json]
"""
import argparse
import http.client
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path.insert(0, HERE)
import workers_throughput as wt  # noqa: E402

DATA = os.environ.get("VERBD_DATA") or os.path.join(ROOT, "..", "shared", "data")


def load():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


class Cluster:
    def __init__(self):
        self.dir = tempfile.mkdtemp(prefix="vso.", dir="/tmp")
        self.script = os.path.join(ROOT, "tests", "support", "pg_cluster.sh")
        self.uri = subprocess.run([self.script, "start", self.dir], check=True, capture_output=True,
                                  text=True).stdout.strip()

    def stop(self):
        r = subprocess.run([self.script, "stop", self.dir], capture_output=True, text=True)
        if r.returncode == 0:
            shutil.rmtree(self.dir, ignore_errors=True)  # its logs; the data went with `stop`
        return r.stdout.strip()


def part_a(opts, cluster):
    rows = []
    for k in opts.workers:
        o = argparse.Namespace(verbd=opts.verbd, cluster=cluster.uri, jobs=opts.jobs, threads=1,
                               max_actions=12, iterations=150, kill_after=0)
        l0 = load()
        r = wt.run(o, k)
        r["load"] = [l0, load()]
        if k != 1:
            r.pop("gap_s_median", None)  # jobs of several workers interleave: no back-to-back gap
        rows.append(r)
        print(json.dumps(r), file=sys.stderr, flush=True)
    return rows


def serve(opts, db):
    p, port = wt.start([opts.verbd, "serve", "--db", db, "--listen", "127.0.0.1:0", "--workers", "0",
                        "--log-level", "error"], "http://127.0.0.1:")
    return p, port


def part_b(opts, cluster):
    db = wt.fresh_database(cluster.uri, "classify")
    procs = [serve(opts, db)]
    rows = []
    try:
        url = f"http://127.0.0.1:{procs[0][1]}"
        for v in ("approach", "push"):
            assert wt.call(url, "POST", "/v1/verbs", {"name": v, "roles": ["agent"]})[0] == 201
            with open(os.path.join(DATA, "kerr", "ww3d", v + ".lisp")) as f:
                st, _ = wt.call(url, "POST", f"/v1/verbs/{v}:import?binding=agent:wubble&wait=30s", f.read(),
                                "text/plain")
            assert st in (200, 201), st
        with open(os.path.join(ROOT, "clients", "curl", "approach-episode.json")) as f:
            body = f.read().encode()
        st, first = wt.call(url, "POST", "/v1/classify", json.loads(body))
        assert st == 200 and first["ranking"][0]["verb"] == "approach", first
        version = first["ranking"][0]["model_version"]
        for replicas in opts.replicas:
            while len(procs) < replicas:
                procs.append(serve(opts, db))
            rows.append(classify_load(opts, procs[:replicas], body, version))
            print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    finally:
        for p, _ in procs:
            p.send_signal(signal.SIGTERM)
            p.wait()
    return rows


def classify_load(opts, procs, body, version):
    lat = [[] for _ in range(opts.clients)]
    bad = []
    stop_at = [0.0]

    def client(i):
        c = http.client.HTTPConnection("127.0.0.1", procs[i % len(procs)][1], timeout=60)
        while time.monotonic() < stop_at[0]:
            t = time.monotonic()
            c.request("POST", "/v1/classify", body=body, headers={"Content-Type": "application/json"})
            r = c.getresponse()
            raw = r.read()
            lat[i].append(time.monotonic() - t)
            if r.status != 200:
                bad.append(r.status)
                continue
            top = json.loads(raw)["ranking"][0]
            if top["verb"] != "approach" or top["model_version"] != version:
                bad.append(top)
        c.close()

    cpu0 = sum(wt.cpu_seconds(p.pid) for p, _ in procs)
    l0 = load()
    stop_at[0] = time.monotonic() + opts.seconds
    t0 = time.monotonic()
    threads = [threading.Thread(target=client, args=(i,)) for i in range(opts.clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall = time.monotonic() - t0
    cpu = sum(wt.cpu_seconds(p.pid) for p, _ in procs) - cpu0
    xs = sorted(x for li in lat for x in li)
    n = len(xs)
    return {"replicas": len(procs), "clients": opts.clients, "requests": n, "wall_s": round(wall, 2),
            "requests_per_s": round(n / wall, 1), "p50_ms": round(1000 * xs[n // 2], 1),
            "p99_ms": round(1000 * xs[min(n - 1, int(n * 0.99))], 1),
            "serve_cpu_ms_per_request": round(1000 * cpu / max(n, 1), 2), "wrong_or_failed": len(bad),
            "load": [l0, load()]}


def part_c(opts, cluster):
    out = []
    for extra in (["--mode", "table"], ["--ns", "10,100,1000", "--latency-samples", "100", "--burst-seconds", "3"]):
        cmd = [sys.executable, os.path.join(HERE, "training_scale.py"), opts.verbd, "--db-cluster", cluster.uri,
               "--data", DATA] + extra
        l0 = load()
        t0 = time.monotonic()
        r = subprocess.run(cmd, capture_output=True, text=True)
        out.append({"command": " ".join(extra), "exit": r.returncode, "wall_s": round(time.monotonic() - t0, 1),
                    "load": [l0, load()], "output": r.stdout + (r.stderr[-2000:] if r.returncode else "")})
        print(out[-1]["output"], file=sys.stderr, flush=True)
    return out


def table(title, rows, keys):
    print(f"\n{title}")
    print("| " + " | ".join(keys) + " |")
    print("|" + " --- |" * len(keys))
    for r in rows:
        print("| " + " | ".join(str(r.get(k, "")) for k in keys) + " |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--verbd", required=True)
    ap.add_argument("--parts", default="a,b,c")
    ap.add_argument("--jobs", type=int, default=60)
    ap.add_argument("--workers", default="1,2,3", help="worker processes per run of (a)")
    ap.add_argument("--replicas", default="1,2")
    ap.add_argument("--clients", type=int, default=4)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--json", action="store_true")
    opts = ap.parse_args()
    opts.verbd = os.path.abspath(opts.verbd)
    opts.workers = [int(x) for x in opts.workers.split(",")]
    opts.replicas = [int(x) for x in opts.replicas.split(",")]
    parts = opts.parts.split(",")
    cluster = Cluster()
    result = {}
    try:
        if "a" in parts:
            result["workers"] = part_a(opts, cluster)
        if "b" in parts:
            result["classify"] = part_b(opts, cluster)
        if "c" in parts:
            result["write_path"] = part_c(opts, cluster)
    finally:
        result["postgres_server_cpu"] = cluster.stop()
    if opts.json:
        print(json.dumps(result, indent=1))
        return 0
    if "workers" in result:
        table("(a) execution jobs per minute", result["workers"],
              ["worker_processes", "jobs", "wall_s", "jobs_per_minute", "worker_cpu_s", "cpu_s_per_job",
               "planning_s_per_job", "in_job_rest_s", "gap_s_median", "every_job_once", "retried", "load"])
    if "classify" in result:
        table("(b) classify through replicas", result["classify"],
              ["replicas", "clients", "requests", "requests_per_s", "p50_ms", "p99_ms",
               "serve_cpu_ms_per_request", "wrong_or_failed", "load"])
    for r in result.get("write_path", []):
        print(f"\n(c) training_scale.py {r['command']} on PostgreSQL (exit {r['exit']}, {r['wall_s']} s, "
              f"load {r['load']})\n{r['output']}")
    print(result["postgres_server_cpu"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
