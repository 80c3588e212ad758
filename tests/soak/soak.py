#!/usr/bin/env python3
"""Soak test for verbd: minutes of mixed load, unexpected errors and RSS.

Starts a real daemon on a fresh database (or speaks to --url) and drives it
from a few client threads with a seeded mix of what clients do: uploads of
demonstrations (labelled and not), relabels, deletes, classify, recognize,
live streams (create, push states, read the SSE events, delete), execution
jobs followed to their end and jobs cancelled while they run. Every answer
is checked against the statuses that request may get; anything else (or no
answer) counts as an unexpected error. The daemon's resident set size is
sampled every few seconds from /proc/<pid>/status (or from the
verbd_resident_memory_bytes gauge of /metrics with --url) and judged by the
rule below.

Python 3 standard library only; not part of CI (it runs for minutes).

    nice -n 10 python3 tests/soak/soak.py                  # warm-up + 10 minutes, build/server/verbd
    python3 tests/soak/soak.py --minutes 1 --threads 2     # a quick look
    python3 tests/soak/soak.py --url http://127.0.0.1:8080 --key KEY

The pass rule, fixed before the run that it judges (session 9):

  1. The soak starts its daemon with small bounded caches, so that they fill
     in the warm-up: --kept-execution-logs 50 (--kept-logs) and
     --http-threads 8 (each HTTP thread that reads holds a SQLite read
     connection with up to 2 MiB of page cache).
  2. The warm-up lasts until every bounded cache the soak can see is full,
     and at least --min-warmup-minutes (1): the gauge
     verbd_kept_execution_logs of /metrics equals --kept-logs, and the
     database file plus its WAL hold at least 2 MiB (a page cache can be
     full). Not full after --max-warmup-minutes (10): FAIL.
  3. Then --minutes (10) of the same load are measured.
  4. PASS when the daemon is alive, no answer was unexpected, and the median
     RSS sample of the last minute is at most --rss-tolerance (10 %) above
     the median RSS sample of the first minute after the warm-up. A drop
     passes. The median, not the lowest sample: it is what the daemon holds
     under this load, work in flight included.

Exit status: 0 on PASS, 1 on FAIL, 2 when the daemon could not be started.
"""

import argparse
import collections
import http.client
import json
import os
import random
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import urllib.parse

VERB = "go"
ROLES = ["agent", "place"]
BINDING = {"agent": "r2", "place": "home"}
LABELS = ["success", "success", "violation", "neither", None]


def go_states(n, agent="r2", place="home"):
    """A go-like trace: n approach steps, then the contact."""
    front = f"InFrontOf({agent},{place})"
    states = [[front]]
    states += [[front, f"DistanceDecreased({agent},{place})"] for _ in range(n)]
    states.append([f"Collision({agent},{place})"])
    return states


def leave_states(agent="r2", place="home"):
    """Reached the place, then left it: a violation of go."""
    return [[f"Collision({agent},{place})"],
            [f"Behind({agent},{place})", f"DistanceIncreased({agent},{place})"]]


def scenario(dx, dy):
    """A go scenario without obstacles: the agent at (10, 10), the place (dx, dy) away."""
    return {"verb": VERB, "objects": [
        {"name": "person", "className": "agent", "x": 10, "y": 10, "heading": 0, "radius": 0.25},
        {"name": "place", "className": "obstacle", "x": 10 + dx, "y": 10 + dy, "radius": 0.5}]}


# How often each operation is picked (relative weights); --mix changes them.
DEFAULT_MIX = {"upload": 20, "label": 8, "classify": 15, "recognize": 15, "stream": 10, "execution": 4, "cancel": 3,
               "reads": 10}


def parse_mix(text):
    """'execution=0,cancel=0' -> {'execution': 0, 'cancel': 0}."""
    out = {}
    for part in filter(None, text.split(",")):
        name, _, weight = part.partition("=")
        if name not in DEFAULT_MIX or not weight.isdigit():
            raise argparse.ArgumentTypeError(f"expected NAME=WEIGHT with NAME one of {', '.join(DEFAULT_MIX)}: {part}")
        out[name] = int(weight)
    return out


class Client:
    """One keep-alive HTTP connection; reconnects after a failure."""

    def __init__(self, url, key, timeout=60):
        u = urllib.parse.urlsplit(url)
        self.host, self.port = u.hostname, u.port or 80
        self.timeout = timeout
        self.headers = {"Authorization": f"Bearer {key}"} if key else {}
        self.conn = None

    def request(self, method, path, body=None, timeout=None):
        """(status, parsed body or text, headers); status 0 when there was no answer."""
        headers = dict(self.headers)
        data = None
        if body is not None:
            data = json.dumps(body).encode()
            headers["Content-Type"] = "application/json"
        for attempt in range(2):
            try:
                if self.conn is None:
                    self.conn = http.client.HTTPConnection(self.host, self.port, timeout=timeout or self.timeout)
                self.conn.request(method, path, body=data, headers=headers)
                r = self.conn.getresponse()
                raw = r.read()
                if r.getheader("Connection", "").lower() == "close":
                    self.close()
                try:
                    parsed = json.loads(raw) if raw else None
                except ValueError:
                    parsed = raw.decode("utf-8", "replace")
                return r.status, parsed, dict(r.getheaders())
            except (OSError, http.client.HTTPException) as e:
                self.close()
                # A keep-alive connection the server closed meanwhile: retry once.
                if attempt == 1 or not isinstance(e, (http.client.RemoteDisconnected, BrokenPipeError,
                                                      ConnectionResetError)):
                    return 0, str(e), {}
        return 0, "unreachable", {}

    def read_events(self, path, seconds):
        """Opens an SSE stream, reads it for up to `seconds`, closes it: (status, bytes read)."""
        conn = http.client.HTTPConnection(self.host, self.port, timeout=seconds)
        try:
            conn.request("GET", path, headers=dict(self.headers, Accept="text/event-stream"))
            r = conn.getresponse()
            if r.status != 200:
                r.read()
                return r.status, 0
            got = 0
            end = time.monotonic() + seconds
            try:
                while time.monotonic() < end:
                    chunk = r.read1(4096) if hasattr(r, "read1") else r.read(1)
                    if not chunk:
                        break
                    got += len(chunk)
            except (OSError, http.client.HTTPException):
                pass  # our own timeout: the stream was still open
            return 200, got
        except (OSError, http.client.HTTPException):
            return 0, 0
        finally:
            conn.close()

    def close(self):
        if self.conn is not None:
            self.conn.close()
            self.conn = None


class Tally:
    """Counts per operation and status, and the unexpected answers."""

    def __init__(self):
        self.lock = threading.Lock()
        self.ops = collections.Counter()
        self.statuses = collections.Counter()
        self.unexpected = collections.Counter()
        self.examples = []

    def check(self, op, status, body, expected):
        with self.lock:
            self.statuses[(op, status)] += 1
            if status in expected:
                return True
            self.unexpected[(op, status)] += 1
            if len(self.examples) < 20:
                self.examples.append(f"{op}: {status} {str(body)[:300]}")
            return False

    def done(self, op):
        with self.lock:
            self.ops[op] += 1


class Soak:
    def __init__(self, args, url, rss, db_bytes):
        self.args = args
        self.url = url
        self.rss = rss
        self.db_bytes = db_bytes  # None with --url
        self.tally = Tally()
        self.demo_ids = collections.deque()
        self.demo_lock = threading.Lock()
        self.scenario_set = None
        self.stop = threading.Event()

    def client(self):
        return Client(self.url, self.args.key)

    def setup(self):
        c = self.client()
        s, b, _ = c.request("POST", "/v1/verbs", {"name": VERB, "roles": ROLES})
        if s not in (201, 409):
            raise RuntimeError(f"cannot create verb {VERB}: {s} {b}")
        for n in (1, 2, 3):
            self.upload(c, random.Random(n), label="success", n=n)
        s, b, _ = c.request("POST", "/v1/scenarios", {"name": "soak", "scenarios": [scenario(2, 0), scenario(3, 1)]})
        if s != 201:
            raise RuntimeError(f"cannot create the scenario set: {s} {b}")
        self.scenario_set = b["id"]

    # ------------------------------------------------------------ operations

    def upload(self, c, rng, label=None, n=None):
        label = label if label is not None else rng.choice(LABELS)
        states = leave_states() if label == "violation" else go_states(n or rng.randint(1, 6))
        body = {"binding": BINDING, "trace": {"states": states}}
        if label:
            body["label"] = label
        s, b, _ = c.request("POST", f"/v1/verbs/{VERB}/demonstrations", body)
        if self.tally.check("upload", s, b, {201}):
            with self.demo_lock:
                self.demo_ids.append(b["id"])
                # Keep the training set bounded so that memory reflects leaks, not a growing model.
                victim = self.demo_ids.popleft() if len(self.demo_ids) > self.args.max_demonstrations else None
            if victim is not None:
                s, b, _ = c.request("DELETE", f"/v1/demonstrations/{victim}")
                self.tally.check("delete", s, b, {204, 404})

    def pick_demo(self, rng):
        with self.demo_lock:
            return rng.choice(self.demo_ids) if self.demo_ids else None

    def label(self, c, rng):
        demo = self.pick_demo(rng)
        if demo is None:
            return
        s, b, _ = c.request("PUT", f"/v1/demonstrations/{demo}/label", {"label": rng.choice(["success", "neither"])})
        self.tally.check("label", s, b, {200, 404})  # 404: deleted by another thread meanwhile

    def classify(self, c, rng):
        s, b, _ = c.request("POST", "/v1/classify", {"trace": {"states": go_states(rng.randint(1, 6))},
                                                     "binding": BINDING})
        self.tally.check("classify", s, b, {200})

    def recognize(self, c, rng):
        states = go_states(rng.randint(1, 6)) if rng.random() < 0.7 else leave_states()
        s, b, _ = c.request("POST", "/v1/recognize", {"trace": {"states": states}, "verbs": [VERB]})
        self.tally.check("recognize", s, b, {200})

    def stream(self, c, rng):
        s, b, _ = c.request("POST", "/v1/streams", {"verbs": [VERB], "binding": BINDING})
        if not self.tally.check("stream", s, b, {201}):
            return
        sid = b["id"]
        for chunk in (go_states(rng.randint(1, 4))[:-1], [["Collision(r2,home)"]]):
            s, b, _ = c.request("POST", f"/v1/streams/{sid}/states", {"states": chunk})
            self.tally.check("stream-states", s, b, {200})
        s, _ = c.read_events(f"/v1/streams/{sid}/events", 0.5)
        self.tally.check("stream-events", s, None, {200, 429, 503})  # 429: this client holds its share; 503: all taken
        s, b, _ = c.request("DELETE", f"/v1/streams/{sid}")
        self.tally.check("stream-delete", s, b, {204})

    def start_execution(self, c, rng, iterations):
        body = {"scenario": self.scenario_set, "index": rng.randint(0, 1), "iterations": iterations,
                "seed": rng.randint(1, 10 ** 6), "max_actions": 10}
        s, b, h = c.request("POST", f"/v1/verbs/{VERB}/executions", body)
        # 429: the queue is full; 503 + Retry-After: the same under shutdown or load.
        if not self.tally.check("execution", s, b, {201, 202, 429, 503}):
            return None
        if s in (429, 503):
            if "Retry-After" not in h:
                self.tally.check("execution-retry-after", 0, b, set())
            return None
        return b["id"]

    def wait_execution(self, c, job, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end and not self.stop.is_set():
            s, b, _ = c.request("GET", f"/v1/executions/{job}")
            if not self.tally.check("execution-get", s, b, {200}):
                return None
            if b.get("status") not in ("queued", "running"):
                return b.get("status")
            time.sleep(0.2)
        return None

    def execution(self, c, rng):
        job = self.start_execution(c, rng, rng.choice([50, 100, 200]))
        if job is None:
            return
        if rng.random() < 0.3:
            s, _ = c.read_events(f"/v1/executions/{job}/events", 2)
            self.tally.check("execution-events", s, None, {200, 429, 503})
        status = self.wait_execution(c, job, 120)
        if status is not None:
            self.tally.check("execution-end", status, None, {"succeeded", "failed"})

    def cancel(self, c, rng):
        job = self.start_execution(c, rng, 2_000_000)
        if job is None:
            return
        time.sleep(rng.uniform(0, 0.5))
        s, b, _ = c.request("POST", f"/v1/executions/{job}:cancel", {})
        self.tally.check("cancel", s, b, {200, 202, 409})  # 409: it ended before the cancel
        status = self.wait_execution(c, job, 60)
        if status is not None:
            self.tally.check("cancel-end", status, None, {"cancelled", "succeeded", "failed"})

    def reads(self, c, rng):
        for path in (f"/v1/verbs/{VERB}", f"/v1/verbs/{VERB}/model", f"/v1/verbs/{VERB}/demonstrations?page_size=20",
                     "/v1/executions?page_size=20", "/readyz", "/metrics"):
            s, b, _ = c.request("GET", path)
            self.tally.check("read", s, b, {200})

    # ------------------------------------------------------------ driving

    def worker(self, index):
        rng = random.Random(self.args.seed * 1000 + index)
        c = self.client()
        weights = dict(DEFAULT_MIX, **self.args.mix)
        funcs = [getattr(self, name) for name in weights]
        weights = list(weights.values())
        while not self.stop.is_set():
            f = rng.choices(funcs, weights)[0]
            try:
                f(c, rng)
            except Exception as e:  # a malformed answer: count it, go on
                self.tally.check(f.__name__, "exception", repr(e), set())
            self.tally.done(f.__name__)
        c.close()

    def caches_full(self):
        """Rule 2: the kept execution logs at their bound and the database big enough to fill a page cache."""
        c = Client(self.url, self.args.key, timeout=10)
        s, b, _ = c.request("GET", "/metrics")
        c.close()
        m = re.search(r"^verbd_kept_execution_logs (\S+)$", b, re.M) if s == 200 and isinstance(b, str) else None
        logs_full = m is not None and int(float(m.group(1))) >= self.args.kept_logs
        db_full = self.db_bytes() >= 2 * 2 ** 20 if self.db_bytes else True
        return logs_full and db_full

    def run(self):
        self.setup()
        threads = [threading.Thread(target=self.worker, args=(i,), daemon=True) for i in range(self.args.threads)]
        for t in threads:
            t.start()
        start = time.monotonic()
        measured = self.args.minutes * 60
        warm_end = None  # seconds from the start when rule 2 was met
        samples = []
        while True:
            now = time.monotonic() - start
            r = self.rss()
            samples.append((now, r))
            if warm_end is None and now >= self.args.min_warmup_minutes * 60 and self.caches_full():
                warm_end = now
                print(f"  warm-up over at {now:.0f} s: the bounded caches are full", flush=True)
            if warm_end is None and now >= self.args.max_warmup_minutes * 60:
                print(f"  warm-up not over after {now:.0f} s: the bounded caches did not fill", flush=True)
                break
            if warm_end is not None and now >= warm_end + measured:
                break
            if not self.args.quiet:
                print(f"  {now:6.0f} s  rss {r / 2 ** 20 if r else 0:7.1f} MiB  ops {sum(self.tally.ops.values()):6d}"
                      f"  unexpected {sum(self.tally.unexpected.values())}", flush=True)
            time.sleep(self.args.sample_seconds)
        self.stop.set()
        for t in threads:
            t.join(timeout=150)
        if warm_end is None:
            return samples, None, None, None
        # Rule 4: the first and the last minute of the measured time.
        window = min(60.0, measured / 2)
        end = samples[-1][0]
        first = [r for t, r in samples if warm_end <= t < warm_end + window]
        last = [r for t, r in samples if t > end - window]
        return samples, warm_end, first, last


def start_daemon(args, workdir):
    db = os.path.join(workdir, "soak.db")
    cmd = [args.binary, "serve", "--listen", "127.0.0.1:0", "--db", db, "--log-level", "warn",
           "--kept-execution-logs", str(args.kept_logs), "--http-threads", "8"] + args.serve_arg
    log = open(os.path.join(workdir, "verbd.log"), "w")
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=log, text=True)
    line = p.stdout.readline()
    m = re.search(r"listening on (http://\S+)", line)
    if not m:
        p.kill()
        raise RuntimeError(f"verbd did not start: {line!r} (log: {log.name})")
    # Keep draining stdout so the daemon never blocks on a full pipe.
    threading.Thread(target=lambda: [None for _ in p.stdout], daemon=True).start()
    return p, m.group(1)


def proc_rss(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return 0
    return 0


def metrics_rss(url, key):
    s, b, _ = Client(url, key, timeout=10).request("GET", "/metrics")
    if s != 200 or not isinstance(b, str):
        return 0
    m = re.search(r"^verbd_resident_memory_bytes (\S+)$", b, re.M)
    return int(float(m.group(1))) if m else 0


def file_bytes(*paths):
    return sum(os.path.getsize(p) for p in paths if os.path.exists(p))


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--minutes", type=float, default=10, help="measured minutes after the warm-up (default 10)")
    ap.add_argument("--min-warmup-minutes", type=float, default=1)
    ap.add_argument("--max-warmup-minutes", type=float, default=10,
                    help="FAIL when the bounded caches are not full by then")
    ap.add_argument("--kept-logs", type=int, default=50,
                    help="the daemon's --kept-execution-logs (pass the same value with --url)")
    ap.add_argument("--threads", type=int, default=4)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--sample-seconds", type=float, default=5)
    ap.add_argument("--max-demonstrations", type=int, default=150, help="older uploads are deleted past this many")
    ap.add_argument("--rss-tolerance", type=float, default=0.10)
    ap.add_argument("--mix", type=parse_mix, default={},
                    help="operation weights, e.g. execution=0,cancel=0 (default: " +
                         ",".join(f"{k}={v}" for k, v in DEFAULT_MIX.items()) + ")")
    ap.add_argument("--url", help="a running daemon (default: start one on a fresh database)")
    ap.add_argument("--key", default=os.environ.get("VERBD_KEY"), help="write API key (default $VERBD_KEY)")
    ap.add_argument("--binary", default=os.path.join(here, "..", "..", "build", "server", "verbd"))
    ap.add_argument("--serve-arg", action="append", default=[], help="extra `verbd serve` argument (repeatable)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder (database, daemon log)")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args()

    # Interrupted (Ctrl-C, or SIGTERM; SIGINT is ignored when started with &):
    # stop the daemon this script started before leaving.
    def interrupted(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, interrupted)
    signal.signal(signal.SIGTERM, interrupted)
    proc = None
    workdir = tempfile.mkdtemp(prefix="verbd-soak-")
    try:
        if args.url:
            url = args.url.rstrip("/")
            rss = lambda: metrics_rss(url, args.key)  # noqa: E731
            db_bytes = None
        else:
            try:
                proc, url = start_daemon(args, workdir)
            except (OSError, RuntimeError) as e:
                print(f"soak: {e}", file=sys.stderr)
                return 2
            rss = lambda: proc_rss(proc.pid)  # noqa: E731
            db = os.path.join(workdir, "soak.db")
            db_bytes = lambda: file_bytes(db, db + "-wal")  # noqa: E731
        print(f"soak: {args.minutes:g} min, {args.threads} threads, seed {args.seed}, against {url}", flush=True)
        soak = Soak(args, url, rss, db_bytes)
        samples, warm_end, first, last = soak.run()
        alive = proc is None or proc.poll() is None
    except KeyboardInterrupt:
        print("soak: interrupted", file=sys.stderr)
        return 130
    finally:
        if proc is not None:
            code = proc.poll()
            if code is None:
                proc.send_signal(signal.SIGTERM)
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    proc.kill()
        if args.keep:
            print(f"soak: kept {workdir}")
        else:
            shutil.rmtree(workdir, ignore_errors=True)

    t = soak.tally
    print("\noperations:", ", ".join(f"{k} {v}" for k, v in sorted(t.ops.items())))
    print("answers:", ", ".join(f"{op} {st}: {n}" for (op, st), n in sorted(t.statuses.items(), key=str)))
    unexpected = sum(t.unexpected.values())
    print(f"unexpected errors: {unexpected}")
    for e in t.examples:
        print("  " + e)
    peak = max(r for _, r in samples)
    mib = 2 ** 20
    print(f"rss peak {peak / mib:.1f} MiB; {len(samples)} samples")
    for minute in range(int(samples[-1][0] // 60) + 1):
        inside = [r for t, r in samples if minute * 60 <= t < (minute + 1) * 60]
        if inside:
            print(f"  minute {minute:2d}: lowest {min(inside) / mib:6.1f}  median {statistics.median(inside) / mib:6.1f} MiB")
    growth = float("inf")
    if warm_end is None:
        print(f"warm-up: the bounded caches were not full after {args.max_warmup_minutes:g} min")
    elif not first or not last:
        print("too few samples to compare")
    else:
        w, f = statistics.median(first), statistics.median(last)
        growth = (f - w) / w if w else float("inf")
        print(f"warm-up {warm_end:.0f} s; rss median of the first minute after it {w / mib:.1f} MiB "
              f"({len(first)} samples), of the last minute {f / mib:.1f} MiB ({len(last)} samples): {growth:+.1%} "
              f"(at most {args.rss_tolerance:+.0%} passes)")
        after = [(t, r) for t, r in samples if t >= warm_end]
        if len(after) >= 2:
            tm = statistics.mean(t for t, _ in after)
            rm = statistics.mean(r for _, r in after)
            var = sum((t - tm) ** 2 for t, _ in after)
            slope = sum((t - tm) * (r - rm) for t, r in after) / var if var else 0.0
            print(f"rss trend after warm-up (least squares): {slope * 60 / mib:+.2f} MiB/min")
    if not alive:
        print("the daemon died during the run")
    ok = alive and unexpected == 0 and growth <= args.rss_tolerance
    print("soak:", "PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
