#!/usr/bin/env python3
"""The issue #20 multi-process test: two API replicas and three workers on one PostgreSQL database.

What it does (on a throwaway cluster of its own, tests/support/pg_cluster.sh, removed at the end):
- replicas A and B (`verbd serve --workers 0`) and three `verbd worker` processes (one simulator thread
  each, the default lease: 10 s, renewed every 2 s) on one fresh database;
- verbs approach and push imported through A (the Kerr ww3d episodes, `wait=30s`); verb go (agent,
  place) with one open scenario;
- --jobs execution jobs (go episodes, --max-actions actions of --iterations UCT iterations: tiny) posted
  one every --pace seconds, alternately through A and B, each with an Idempotency-Key (a post that
  gets no answer or a 503 — its replica is shutting down — is retried with the same key through the
  other);
- meanwhile labelled demonstrations of a fourth verb, carry, uploaded alternately through A and B the
  same way; the acknowledged ones (201 and an id) are recorded;
- once --kill-after jobs ended, one longer job (--held-iterations per decision) is posted, and the worker
  that runs it is SIGKILLed while it holds it (frozen with SIGSTOP, then checked through the job's
  `worker` field, then killed) and not replaced; once --restart-after jobs ended, replica B is stopped
  (SIGTERM) and started again on the same database;
- after the restart: one approach demonstration uploaded through the new B (`wait=10s`) makes a new
  approach model; classify through A must answer with that model_version (the time it took is printed).

Passes (exit 0) when: every acknowledged job is listed once and nothing else (no lost job, no extra),
each `succeeded` with a robot demonstration of its own (no duplicate: go holds exactly as many
demonstrations as jobs), the killed worker's job ran again (attempts 2); every acknowledged carry
demonstration is readable through both replicas and carry holds exactly those; classify through B
answers with the approach model version A built, and through A with the version B's upload built.
Exit 1 with the failed checks otherwise; exit 77 (ctest: skipped) when the authors' ww3d data or the
PostgreSQL server binaries are absent. Takes ~1-3 minutes on 2 shared cores; ctest runs it as
`soak_multi_process` (labels soak, postgres). Standard library only.

    python3 tests/soak/multi_process.py --verbd build/server/verbd [--jobs 200] [--json]
"""
import argparse
import json
import os
import signal
import socket
import sys
import threading
import time
import urllib.error
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path.insert(0, os.path.join(ROOT, "tests", "bench"))
import workers_throughput as wt  # noqa: E402
from scale_out import Cluster, DATA  # noqa: E402


def call(url, method, path, body=None, content_type="application/json", key=None):
    """(status, body); status None when the replica gave no answer (refused, reset, timed out)."""
    data = None
    headers = {}
    if body is not None:
        data = body.encode() if isinstance(body, str) else json.dumps(body).encode()
        headers["Content-Type"] = content_type
    if key:
        headers["Idempotency-Key"] = key
    req = urllib.request.Request(url + path, data=data, method=method, headers=headers)
    try:
        with urllib.request.urlopen(req, timeout=60) as res:
            return res.status, json.loads(res.read() or b"null")
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"null")
    except (urllib.error.URLError, ConnectionError, socket.timeout, OSError):
        return None, None


class Replicas:
    def __init__(self, opts, db):
        self.opts, self.db = opts, db
        self.lock = threading.Lock()
        self.unanswered = 0  # posts retried through the other replica
        self.procs = [self.serve(), self.serve()]
        self.urls = [f"http://127.0.0.1:{port}" for _, port in self.procs]

    def serve(self):
        return wt.start([self.opts.verbd, "serve", "--db", self.db, "--listen", "127.0.0.1:0", "--workers", "0",
                         "--execution-queue", str(self.opts.jobs + 10), "--log-level", "error"],
                        "http://127.0.0.1:")

    def url(self, i):
        with self.lock:
            return self.urls[i % 2] or self.urls[(i + 1) % 2]

    def post(self, i, path, body, key):
        """POST through replica i % 2; no answer, or a 503 (shutting down, busy): the same key through the
        other, until one answers."""
        for attempt in range(40):
            status, res = call(self.url(i + attempt), "POST", path, body, key=key)
            if status is not None and status != 503:
                return status, res
            with self.lock:
                self.unanswered += 1
            time.sleep(0.25)
        return None, None

    def restart_b(self):
        """SIGTERM to B while clients still post to it (refused posts go to A with their key), then a new B."""
        p, _ = self.procs[1]
        p.send_signal(signal.SIGTERM)
        p.wait()
        proc = self.serve()
        with self.lock:
            self.procs[1] = proc
            self.urls[1] = f"http://127.0.0.1:{proc[1]}"

    def stop(self):
        for p, _ in self.procs:
            p.send_signal(signal.SIGTERM)
            p.wait()


def listing(url):
    out, token = [], None
    while True:
        _, page = call(url, "GET", "/v1/executions?verb=go&page_size=100" + (f"&page_token={token}" if token else ""))
        out += page["executions"]
        token = page.get("next_page_token")
        if not token:
            return out


def kill_a_worker_mid_job(replicas, procs, jobs, scenario, opts, host):
    """SIGKILL the worker that runs a job of its own: a long one (--held-iterations per decision, a
    second or more), posted now and acknowledged like the others, so that one worker surely holds a
    job (the tiny ones run for ~20 ms: a worker chosen beforehand held one at a look only by chance).
    The holder is frozen (SIGSTOP) first, so that the job cannot end between the look and the kill;
    a COMMIT it had already sent still lands, so the look waits for that first. None when the long
    job ended before its worker could be frozen (then the caller tries again)."""
    st, j = replicas.post(0, "/v1/verbs/go/episodes",
                          {"scenario": scenario, "index": 0, "max_actions": opts.max_actions,
                           "iterations": opts.held_iterations}, f"job-held-{len(jobs)}")
    if st != 202:
        return None
    jobs.append(j["id"])
    by_pid = {p.pid: p for p in procs}
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        _, row = call(replicas.url(0), "GET", f"/v1/executions/{j['id']}")
        worker = (row or {}).get("worker") or ""
        if row and row["status"] in ("succeeded", "failed", "cancelled"):
            return None
        parts = worker.split(":")
        if row and row["status"] == "running" and len(parts) >= 2 and parts[0] == host \
                and parts[1].isdigit() and int(parts[1]) in by_pid:
            victim = by_pid[int(parts[1])]
            victim.send_signal(signal.SIGSTOP)
            time.sleep(0.3)
            _, row = call(replicas.url(0), "GET", f"/v1/executions/{j['id']}")
            if row and row["status"] == "running" and row.get("worker") == worker:
                victim.kill()
                victim.wait()
                procs.remove(victim)
                return j["id"]
            victim.send_signal(signal.SIGCONT)
            return None
        time.sleep(0.02)
    return None


def run(opts):
    cluster = Cluster()
    procs, replicas, failures, report = [], None, [], {}
    try:
        db = wt.fresh_database(cluster.uri, "multi")
        replicas = Replicas(opts, db)
        a = replicas.url(0)
        for v in ("approach", "push"):
            assert call(a, "POST", "/v1/verbs", {"name": v, "roles": ["agent"]})[0] == 201
            with open(os.path.join(DATA, "kerr", "ww3d", v + ".lisp")) as f:
                st, _ = call(a, "POST", f"/v1/verbs/{v}:import?binding=agent:wubble&wait=30s", f.read(), "text/plain")
            assert st in (200, 201), st
        for v, roles in (("go", ["agent", "place"]), ("carry", ["agent", "place"])):
            assert call(a, "POST", "/v1/verbs", {"name": v, "roles": roles})[0] == 201
        st, scen = call(a, "POST", "/v1/scenarios?verb=go&name=multi", wt.SCENARIO, "application/yaml")
        assert st == 201, scen
        with open(os.path.join(ROOT, "clients", "curl", "approach-episode.json")) as f:
            episode = json.load(f)
        query = dict(episode, verbs=["approach"])
        model_a, t1 = None, time.monotonic()
        while not (model_a or {}).get("version") and time.monotonic() - t1 < 60:  # the import's build
            _, model_a = call(a, "GET", "/v1/verbs/approach/model?kind=signature")
            time.sleep(0.1)
        assert (model_a or {}).get("version"), f"no approach model after the import: {model_a}"
        st, on_b = call(replicas.url(1), "POST", "/v1/classify", query)
        if st != 200 or on_b["ranking"][0]["model_version"] != model_a["version"]:
            failures.append(f"classify through B: {st} {on_b} (A's approach model: version {model_a['version']})")

        for _ in range(3):
            procs.append(wt.start([opts.verbd, "worker", "--db", db, "--listen", "127.0.0.1:0", "--workers", "1",
                                   "--log-level", "error"], "http://127.0.0.1:")[0])
        cpu0 = {p.pid: wt.cpu_seconds(p.pid) for p in procs}
        t0 = time.monotonic()
        jobs, demos, done = [], [], threading.Event()

        def post_jobs():
            for i in range(opts.jobs):
                st, j = replicas.post(i, "/v1/verbs/go/episodes",
                                      {"scenario": scen["id"], "index": 0, "max_actions": opts.max_actions,
                                       "iterations": opts.iterations}, f"job-{i}")
                if st == 202:
                    jobs.append(j["id"])
                else:
                    failures.append(f"job {i} not acknowledged: {st} {j}")
                time.sleep(opts.pace)

        def post_demos():
            i = 0
            while not done.is_set():
                body = {"label": "success" if i % 5 else "violation", "binding": {"agent": "r2", "place": "dock"},
                        "trace": {"states": [["InFrontOf(r2,dock)"], ["InFrontOf(r2,dock)", f"Near{i % 7}(r2,dock)"],
                                             ["Collision(r2,dock)"]]}}
                st, d = replicas.post(i, "/v1/verbs/carry/demonstrations", body, f"demo-{i}")
                if st == 201:
                    demos.append(d["id"])
                i += 1
                time.sleep(0.05)

        poster = threading.Thread(target=post_jobs)
        uploader = threading.Thread(target=post_demos)
        poster.start()
        uploader.start()
        ended, killed_job, restarted, host = {}, None, False, socket.gethostname()
        cross = None
        deadline = time.monotonic() + opts.limit
        while (poster.is_alive() or len(ended) < len(jobs)) and time.monotonic() < deadline:
            time.sleep(0.2)
            rows = listing(replicas.url(0))
            for j in rows:
                if j["status"] in ("succeeded", "failed", "cancelled"):
                    ended[j["id"]] = j
            if killed_job is None and len(ended) >= opts.kill_after:
                killed_job = kill_a_worker_mid_job(replicas, procs, jobs, scen["id"], opts, host)
                if killed_job:
                    report["killed_at_s"] = round(time.monotonic() - t0, 1)
            if not restarted and len(ended) >= opts.restart_after:
                replicas.restart_b()
                restarted = True
                report["restarted_at_s"] = round(time.monotonic() - t0, 1)
                # A model built through the restarted B, used by A.
                b = replicas.url(1)
                st, d = call(b, "POST", "/v1/verbs/approach/demonstrations?wait=10s",
                             {"label": "success", "binding": {"agent": "wubble"}, "trace": episode["trace"]})
                # The build may fall to a trainer of any process, one starved of CPU too (ASan): waited
                # for up to a minute, so that only the cross-replica part below is timed.
                t1 = time.monotonic()
                while True:
                    _, model_b = call(b, "GET", "/v1/verbs/approach/model?kind=signature")
                    if (model_b or {}).get("version", 0) > model_a["version"] or time.monotonic() - t1 > 60:
                        break
                    time.sleep(0.1)
                model_b = model_b or {"version": 0}
                t1 = time.monotonic()
                while time.monotonic() - t1 < 5:
                    st, on_a = call(replicas.url(0), "POST", "/v1/classify", query)
                    if st == 200 and on_a["ranking"][0]["model_version"] == model_b["version"]:
                        cross = round(time.monotonic() - t1, 3)
                        break
                    time.sleep(0.01)
                if cross is None or model_b["version"] <= model_a["version"]:
                    failures.append(f"classify through A after B's upload: {on_a} (B's model {model_b['version']})")
        wall = time.monotonic() - t0
        done.set()
        poster.join()
        uploader.join()
        cpu = sum(wt.cpu_seconds(p.pid) - cpu0[p.pid] for p in procs)  # the killed worker's is lost (no longer in procs)

        # Checks, through both replicas.
        rows = listing(replicas.url(1))
        ids = [j["id"] for j in rows]
        if sorted(ids) != sorted(jobs) or len(set(ids)) != len(ids):
            failures.append(f"jobs listed {len(ids)} ({len(set(ids))} distinct), acknowledged {len(jobs)}")
        not_ok = [j["id"] for j in rows if j["status"] != "succeeded"]
        if not_ok:
            failures.append(f"jobs not succeeded: {not_ok[:10]}")
        robot = [j.get("demonstration") for j in rows]
        if None in robot or len(set(robot)) != len(robot):
            failures.append("a job without a demonstration of its own")
        _, go = call(replicas.url(0), "GET", "/v1/verbs/go")
        if go["demonstrations"] != len(jobs):
            failures.append(f"go holds {go['demonstrations']} demonstrations for {len(jobs)} jobs")
        by_id = {j["id"]: j for j in rows}
        if killed_job is None:
            failures.append("no worker was killed mid-job")
        elif by_id.get(killed_job, {}).get("attempts") != 2:
            failures.append(f"the killed job {killed_job}: {by_id.get(killed_job)}")
        if not restarted:
            failures.append("replica B was not restarted")
        missing = [d for d in demos for u in (replicas.url(0), replicas.url(1))
                   if call(u, "GET", f"/v1/demonstrations/{d}")[0] != 200]
        _, carry = call(replicas.url(1), "GET", "/v1/verbs/carry")
        if missing or carry["demonstrations"] != len(demos):
            failures.append(f"carry: {len(missing)} acknowledged missing, holds {carry['demonstrations']} "
                            f"for {len(demos)} acknowledged")
        report.update({"jobs_acknowledged": len(jobs), "jobs_listed": len(ids),
                       "succeeded": sum(1 for j in rows if j["status"] == "succeeded"),
                       "retried": sum(1 for j in rows if j["attempts"] > 1), "killed_job": killed_job,
                       "carry_acknowledged": len(demos),
                       "posts_retried_elsewhere": replicas.unanswered, "cross_replica_model_s": cross, "wall_s": round(wall, 1),
                       "surviving_workers_cpu_s": round(cpu, 2), "failures": failures})
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
                p.wait()
        if replicas:
            replicas.stop()
        report["postgres_server_cpu"] = cluster.stop()
    return report


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--verbd", required=True)
    ap.add_argument("--jobs", type=int, default=200)
    ap.add_argument("--max-actions", type=int, default=8)
    ap.add_argument("--iterations", type=int, default=100)
    ap.add_argument("--pace", type=float, default=0.1, help="seconds between two job posts")
    ap.add_argument("--held-iterations", type=int, default=5000,
                    help="UCT iterations per decision of the job whose worker is killed (it must run a while)")
    ap.add_argument("--kill-after", type=int, default=30)
    ap.add_argument("--restart-after", type=int, default=60)
    ap.add_argument("--limit", type=float, default=600, help="seconds before giving up on the jobs")
    ap.add_argument("--json", action="store_true")
    opts = ap.parse_args()
    opts.verbd = os.path.abspath(opts.verbd)
    ww3d = os.path.join(DATA, "kerr", "ww3d")
    if not os.path.isdir(ww3d):
        print(f"SKIP: the authors' data is not at {ww3d} (set VERBD_DATA)")
        return 77
    report = run(opts)
    print(json.dumps(report, indent=None if not opts.json else 1))
    print("PASS" if not report.get("failures") else "FAIL: " + "; ".join(report["failures"]))
    return 0 if report.get("failures") == [] else 1


if __name__ == "__main__":
    sys.exit(main())
