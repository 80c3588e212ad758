#!/usr/bin/env python3
"""What a labelled upload costs as one verb's stored demonstrations grow (issue #16, "Benchmarks").

Rules fixed before any figure was measured:
- One verb per daemon; a fresh `verbd serve` on a temporary file for every N, default flags.
- The N stored demonstrations are loaded fast, through `POST /v1/verbs/{verb}:import` of generated Kerr
  Lisp files (chunks of --chunk episodes), 90 % labelled success and 10 % violation; the figures are
  taken once the daemon's models include every change (its model-ready events, GET …/model/events:
  trained_through >= changes; a daemon that trains inside the write has no such route and is caught up at
  every answer).
- `states` mode (default): verb go (agent, place); the traces are the WW2D scripted teacher's runs of
  --pool generated go scenarios (`verbd scenarios generate` + `verbd simulate --teacher --json`, 23–73
  steps, the relational state of every step), cycled to reach N, stored as fluents. `ww3d` mode: verb push
  (agent), the Kerr ww3d push episodes (<data>/kerr/ww3d/push.lisp, ~600 steps, ~84 fluents,
  ~1 500 Allen tokens), repeated. Every timed upload is one trace of the same pool, as JSON, label success.
- Per N, in this order:
  1. database size (file + WAL) after the load;
  2. model lag: one labelled upload without `wait` (the events connection opened before it), then its
     model-ready events until trained_through >= the upload's training.change: the time from sending the upload until then, the
     median of --lag-samples; then the build that took, per model kind, from /metrics
     verbd_training_build_seconds (sum/count deltas around it: "add"), and the rest of the lag (the lag
     minus those: reading, writing, waking up, and whatever a kind's timer leaves out);
  3. one stored success relabelled violation (the signature cannot be updated incrementally: a full retrain),
     timed the same way ("relabel");
  4. ack latency: --latency-samples sequential labelled uploads without `wait` (p50, p99, max);
  5. throughput: 4 client threads uploading labelled demonstrations for --burst-seconds (answers/s), then
     the time until the daemon has trained them all (catch-up);
  6. daemon VmRSS and VmHWM.
  A phase stops early after --phase-limit seconds (a daemon that trains in the write at large N) and the
  table says how many samples it took.
- Aims (reported, never enforced): ack p99 <= 20 ms at every N; >= 1 000 uploads/s with 4 clients; the
  model includes an upload within 1 s at N <= 10^3.
- `table` mode: the issue's table rerun the same way: verb push, ww3d push episodes imported to N (default
  53, 281, 1034), then --table-uploads single labelled 3-state uploads (each timed: ack) and one import of
  the 25 episodes of push.lisp (timed: its answer).
Exit status: non-zero only on errors (a refused request, a daemon that does not start).

Usage: python3 tests/bench/training_scale.py build/server/verbd [--mode states|ww3d|table] [--ns 10,100,1000]
         [--pool 100] [--chunk 2000] [--latency-samples 200] [--burst-seconds 5] [--phase-limit 180]
         [--db-cluster postgresql://verbd@127.0.0.1:55405/postgres]   (the same on PostgreSQL, issue #20)
"""
import argparse, http.client, json, os, re, statistics, subprocess, sys, tempfile, threading, time

# The authors' data: --data, else $VERBD_DATA, else ../shared/data beside the checkout.
DEFAULT_DATA = os.environ.get("VERBD_DATA") or os.path.join(
    os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared", "data")

p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
p.add_argument("verbd")
p.add_argument("--mode", choices=["states", "ww3d", "table"], default="states")
p.add_argument("--ns", default=None, help="comma-separated N (default: states 10..10^5, ww3d 10..10^3, table 53,281,1034)")
p.add_argument("--pool", type=int, default=100, help="distinct generated go traces (states mode)")
p.add_argument("--chunk", type=int, default=2000, help="episodes per import while loading")
p.add_argument("--latency-samples", type=int, default=200)
p.add_argument("--lag-samples", type=int, default=3)
p.add_argument("--burst-seconds", type=float, default=5.0)
p.add_argument("--phase-limit", type=float, default=180.0, help="seconds after which a phase stops sampling")
p.add_argument("--table-uploads", type=int, default=3)
p.add_argument("--data", default=DEFAULT_DATA, help="the authors' data folder (ww3d and table modes)")
p.add_argument("--kerr-push", default=None, help="default: <data>/kerr/ww3d/push.lisp")
p.add_argument("--log", default=None, help="keep the daemons' logs in this folder")
p.add_argument("--db-cluster", default=None,
               help="a libpq URI of a PostgreSQL cluster's postgres database: each daemon gets a fresh database "
                    "there (psql creates it) instead of a temporary SQLite file; the size column is then "
                    "pg_database_size")
args = p.parse_args()
default_ns = {"states": "10,100,1000,10000,100000", "ww3d": "10,100,1000", "table": "53,281,1034"}
ns = [int(x) for x in (args.ns or default_ns[args.mode]).split(",")]
args.kerr_push = args.kerr_push or os.path.join(args.data, "kerr", "ww3d", "push.lisp")
if args.mode != "states" and not os.path.exists(args.kerr_push):
    sys.exit(f"training_scale: {args.kerr_push} not found (the authors' data; give --data): skipped")


class Fail(Exception):
    pass


# ---- the daemon and HTTP
class Daemon:
    def __init__(self):
        self.dir = tempfile.mkdtemp(prefix="verbd-bench-")
        self.db = os.path.join(self.dir, "v.db")
        if args.db_cluster:
            name = f"bench_write_{os.getpid()}_{time.time_ns()}"
            subprocess.run(["psql", args.db_cluster, "-q", "-c", f"CREATE DATABASE {name}"], check=True)
            self.pg_name = name
            self.db = re.sub(r"/postgres(\?|$)", "/" + name + r"\1", args.db_cluster, count=1)
        log = open(os.path.join(args.log or self.dir, f"verbd-{os.getpid()}-{time.time_ns()}.log"), "w")
        self.proc = subprocess.Popen([args.verbd, "serve", "--listen", "127.0.0.1:0", "--db", self.db,
                                      "--log-level", "warn"], stdout=subprocess.PIPE, stderr=log, text=True)
        line = self.proc.stdout.readline()
        m = re.search(r":(\d+) ", line)
        if not m:
            raise Fail(f"the daemon did not start: {line!r}")
        self.port = int(m.group(1))
        self.local = threading.local()
        self.trains_later = False

    def conn(self):
        c = getattr(self.local, "c", None)
        if c is None:
            c = self.local.c = http.client.HTTPConnection("127.0.0.1", self.port, timeout=600)
        return c

    def call(self, method, path, body=None, ctype="application/json", ok=(200, 201, 204)):
        data = body if isinstance(body, (bytes, type(None))) else (body.encode() if isinstance(body, str) else json.dumps(body).encode())
        headers = {"Content-Type": ctype} if data is not None else {}
        for attempt in range(2):
            c = self.conn()
            try:
                c.request(method, path, body=data, headers=headers)
                r = c.getresponse()
                raw = r.read()
                break
            except (http.client.HTTPException, OSError):
                c.close()
                self.local.c = None
                if attempt:
                    raise
        if r.status not in ok:
            raise Fail(f"{method} {path}: {r.status} {raw[:300]!r}")
        if r.getheader("Connection", "").lower() == "close":
            c.close()
            self.local.c = None
        text = raw.decode()
        if '"training"' in text:
            self.trains_later = True  # the daemon answers before it trains
        return json.loads(text) if text and r.getheader("Content-Type", "").find("json") >= 0 else text

    def metrics(self):
        out = {}
        for line in self.call("GET", "/metrics").splitlines():
            m = re.match(r'verbd_training_build_seconds_(sum|count)\{[^}]*kind="([^"]+)"[^}]*\}\s+(\S+)', line)
            if m:
                out[(m.group(2), m.group(1))] = float(m.group(3))
        return out

    def model(self, verb):
        return self.call("GET", f"/v1/verbs/{verb}/model?kind=signature", ok=(200, 404, 409))

    def caught_up(self, verb, change=None):
        m = self.model(verb)
        if not isinstance(m, dict) or "trained_through" not in m:
            return not self.trains_later  # no model yet; or a daemon that trains inside the write
        if change is not None:
            return m["trained_through"] >= change
        return not m.get("pending", False)

    def events(self, verb):
        """The verb's model-ready events (SSE), or None on a daemon without them."""
        e = Events(self.port, verb)
        return e if e.ok else None

    def wait_caught_up(self, verb, change=None, limit=3600.0, events=None):
        """Until the models include `change` (None: every change so far); the seconds it took. Follows the
        model-ready events where the daemon has them (polling GET …/model at N = 10^5 would load the
        daemon: the answer lists every trained id), else polls."""
        t0 = time.perf_counter()
        ev = events or self.events(verb)
        if ev is not None:
            try:
                ev.until(lambda e: e["trained_through"] >= (e["changes"] if change is None else change), limit)
            finally:
                if events is None:
                    ev.close()
            return time.perf_counter() - t0
        while not self.caught_up(verb, change):
            if time.perf_counter() - t0 > limit:
                raise Fail(f"training of {verb} not caught up after {limit} s")
            time.sleep(0.002)
        return time.perf_counter() - t0

    def size(self):
        if args.db_cluster:
            out = subprocess.run(["psql", args.db_cluster, "-tA", "-c", f"SELECT pg_database_size('{self.pg_name}')"],
                                 check=True, capture_output=True, text=True).stdout
            return int(out.strip())
        return sum(os.path.getsize(self.db + s) for s in ("", "-wal") if os.path.exists(self.db + s))

    def rss(self):
        st = open(f"/proc/{self.proc.pid}/status").read()
        return tuple(int(re.search(k + r":\s+(\d+)", st).group(1)) for k in ("VmRSS", "VmHWM"))

    def stop(self):
        self.proc.terminate()
        self.proc.wait()


class Events:
    """GET /v1/verbs/{verb}/model/events: the latest model-ready event's data in `state`."""
    def __init__(self, port, verb):
        self.c = http.client.HTTPConnection("127.0.0.1", port, timeout=3600)
        self.c.request("GET", f"/v1/verbs/{verb}/model/events")
        self.r = self.c.getresponse()
        self.ok = self.r.status == 200
        self.state = None
        if not self.ok:
            self.r.read()
            self.close()
        else:
            self.next()  # the current state comes at once

    def next(self):
        data = None
        while True:
            line = self.r.readline()
            if not line:
                raise Fail("the model events ended")
            line = line.decode().rstrip("\r\n")
            if line.startswith("data:"):
                data = json.loads(line[5:])
            elif not line and data is not None:
                self.state = data
                return data

    def until(self, done, limit):
        self.c.sock.settimeout(limit)
        while not done(self.state):
            self.next()

    def close(self):
        self.c.close()


# ---- traces
def go_pool(n):
    """The scripted teacher's go runs: a list of states traces (each a list of lists of propositions)."""
    d = tempfile.mkdtemp(prefix="verbd-bench-go-")
    yaml = os.path.join(d, "go.yaml")
    subprocess.run([args.verbd, "scenarios", "generate", "--verb", "go", "--count", str(n), "--seed", "16",
                    "--out", yaml], check=True)
    pool = []
    for i in range(n):
        out = subprocess.run([args.verbd, "simulate", "--scenarios", yaml, "--index", str(i), "--teacher", "--json"],
                             check=True, capture_output=True, text=True).stdout
        pool.append([s["state"] for s in json.loads(out)["trajectory"]["steps"]])
    return pool


def states_to_fluents(states):
    """Maximal runs of each proposition, half-open [start, end)."""
    out, open_at = [], {}
    for k, state in enumerate(states + [[]]):
        now = set(state)
        for prop in list(open_at):
            if prop not in now:
                out.append((prop, open_at.pop(prop), k))
        for prop in state:
            open_at.setdefault(prop, k)
    return sorted(out, key=lambda f: (f[1], f[0]))


def lisp_episode(i, fluents):
    return f"({i}\n (\n" + "".join(f'  ("{p}" {s} {e})\n' for p, s, e in fluents) + " )\n)\n"


def kerr_episodes(path):
    """The episode blocks of a Kerr Lisp file, each as (fluents) parsed back."""
    text = open(path).read()
    blocks = re.split(r"(?m)^\((?=\d+\s*$)", text)[1:]
    return [[(m.group(1), int(m.group(2)), int(m.group(3))) for m in re.finditer(r'\("([^"]+)"\s+(\d+)\s+(\d+)\)', b)]
            for b in blocks]


class Workload:
    def __init__(self, mode):
        if mode == "states":
            self.verb, self.roles, self.binding = "go", ["agent", "place"], {"agent": "person", "place": "place"}
            states = go_pool(args.pool)
            self.fluents = [states_to_fluents(s) for s in states]
            self.uploads = [{"label": "success", "binding": self.binding, "trace": {"states": s}} for s in states]
        else:
            self.verb, self.roles, self.binding = "push", ["agent"], {"agent": "wubble"}
            self.fluents = kerr_episodes(args.kerr_push)
            self.uploads = [{"label": "success", "binding": self.binding,
                             "trace": {"fluents": [{"p": p, "start": s, "end": e} for p, s, e in f],
                                       "length": max(e for _, _, e in f)}} for f in self.fluents]
        self.uploads = [json.dumps(u).encode() for u in self.uploads]  # encoded once: the clients stay cheap
        self.qbinding = ",".join(f"{r}:{o}" for r, o in self.binding.items())
        self.next = 0
        self.lock = threading.Lock()

    def upload_body(self):
        with self.lock:
            self.next += 1
            return self.uploads[self.next % len(self.uploads)]

    def load(self, d, n):
        """Imports n episodes, every tenth labelled violation, in chunks."""
        done = 0
        while done < n:
            k = min(args.chunk, n - done)
            for label, idx in (("success", [i for i in range(done, done + k) if i % 10 != 9]),
                               ("violation", [i for i in range(done, done + k) if i % 10 == 9])):
                if idx:
                    text = "".join(lisp_episode(i, self.fluents[i % len(self.fluents)]) for i in idx)
                    d.call("POST", f"/v1/verbs/{self.verb}:import?label={label}&binding={self.qbinding}", text, "text/plain")
            done += k


# ---- measuring
def pct(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))] if xs else float("nan")


def change_of(resp):
    t = resp.get("training") if isinstance(resp, dict) else None
    return t["change"] if t else None


def timed_training(d, verb, act):
    """act() sends one write; the time until the model includes it, and the builds per kind it took."""
    d.wait_caught_up(verb)
    before = d.metrics()
    ev = d.events(verb)
    try:
        t0 = time.perf_counter()
        resp = act()
        d.wait_caught_up(verb, change_of(resp), events=ev)
        lag = time.perf_counter() - t0
    finally:
        if ev is not None:
            ev.close()
    after = d.metrics()
    builds = {}
    for kind in sorted({k for k, _ in after}):
        dc = after.get((kind, "count"), 0) - before.get((kind, "count"), 0)
        if dc > 0:
            builds[kind] = (after[(kind, "sum")] - before.get((kind, "sum"), 0)) / dc
    return lag, builds


def fmt_builds(b, lag):
    """The per-kind build times, and the rest of the lag: what the kinds' timers do not hold (reading the
    delta, writing the models, waking up; on a trainer that times only a kind's serialization, its training)."""
    if not b:
        return "n/a"
    return ", ".join(f"{k} {v * 1e3:.1f}" for k, v in b.items()) + f", rest {(lag - sum(b.values())) * 1e3:.0f}"


def measure(w, n):
    d = Daemon()
    try:
        d.call("POST", "/v1/verbs", {"name": w.verb, "roles": w.roles})
        t0 = time.perf_counter()
        w.load(d, n)
        d.wait_caught_up(w.verb)
        load_s = time.perf_counter() - t0
        row = {"N": n, "load_s": load_s, "db_mib": d.size() / 2**20}
        path = f"/v1/verbs/{w.verb}/demonstrations"
        lags, adds = [], {}
        t_phase = time.perf_counter()
        for _ in range(args.lag_samples):
            lag, b = timed_training(d, w.verb, lambda: d.call("POST", path, w.upload_body()))
            lags.append(lag)
            for k, v in b.items():
                adds.setdefault(k, []).append(v)
            if time.perf_counter() - t_phase > args.phase_limit:
                break
        row["lag_s"] = statistics.median(lags)
        row["lag_n"] = len(lags)
        row["add"] = {k: statistics.median(v) for k, v in adds.items()}
        first = d.call("GET", f"{path}?page_size=1")["demonstrations"][0]["id"]
        row["relabel_s"], row["relabel"] = timed_training(
            d, w.verb, lambda: d.call("PUT", f"/v1/demonstrations/{first}/label", {"label": "violation"}))
        d.wait_caught_up(w.verb)
        lat = []
        t_phase = time.perf_counter()
        for _ in range(args.latency_samples):
            t = time.perf_counter()
            d.call("POST", path, w.upload_body())
            lat.append(time.perf_counter() - t)
            if time.perf_counter() - t_phase > args.phase_limit:
                break
        row["lat"] = (pct(lat, 0.5), pct(lat, 0.99), max(lat), len(lat))
        d.wait_caught_up(w.verb)
        counts, last = [0] * 4, [0.0] * 4
        t_burst = time.perf_counter()
        end = t_burst + args.burst_seconds
        errors = []

        def client(i):
            try:
                while time.perf_counter() < end:
                    d.call("POST", path, w.upload_body())
                    counts[i] += 1
                    last[i] = time.perf_counter()
            except Exception as e:  # reported after the join
                errors.append(e)
        threads = [threading.Thread(target=client, args=(i,)) for i in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        if errors:
            raise Fail(f"burst: {errors[0]}")
        row["tput"] = sum(counts) / max(1e-9, max(last) - t_burst)
        row["burst_n"] = sum(counts)
        row["catchup_s"] = d.wait_caught_up(w.verb)
        row["rss"] = d.rss()
        return row
    finally:
        d.stop()


def table_mode():
    w = Workload("ww3d")
    push25 = open(args.kerr_push).read()
    three = {"label": "success", "binding": w.binding,
             "trace": {"states": [["InFrontOf(wubble,box0)"], ["InFrontOf(wubble,box0)", "Motion(wubble,)"],
                                  ["Collision(wubble,box0)"]]}}
    print("| demonstrations stored | one labelled upload (s) | one import of 25 episodes (s) |")
    print("| --- | --- | --- |")
    for n in ns:
        d = Daemon()
        try:
            d.call("POST", "/v1/verbs", {"name": w.verb, "roles": w.roles})
            done = 0
            while done < n:  # every episode success here, as the table did
                k = min(args.chunk, n - done)
                text = "".join(lisp_episode(i, w.fluents[i % len(w.fluents)]) for i in range(done, done + k))
                d.call("POST", f"/v1/verbs/{w.verb}:import?label=success&binding={w.qbinding}", text, "text/plain")
                done += k
            d.wait_caught_up(w.verb)
            ups = []
            for _ in range(args.table_uploads):
                t = time.perf_counter()
                d.call("POST", f"/v1/verbs/{w.verb}/demonstrations", three)
                ups.append(time.perf_counter() - t)
            d.wait_caught_up(w.verb)
            t = time.perf_counter()
            d.call("POST", f"/v1/verbs/{w.verb}:import?label=success&binding={w.qbinding}", push25, "text/plain")
            imp = time.perf_counter() - t
            print(f"| {n} | {min(ups):.3f}–{max(ups):.3f} | {imp:.3f} |", flush=True)
        finally:
            d.stop()


def main():
    if args.mode == "table":
        table_mode()
        return
    w = Workload(args.mode)
    print(f"mode {args.mode}, verb {w.verb}, {len(w.fluents)} distinct traces; times in ms unless marked")
    print("| N | load (s) | db (MiB) | ack p50 | ack p99 | ack max (samples) | 4-client uploads/s (answers) "
          "| model includes upload (ms) | build per kind, add one success (ms) | relabel: includes (ms) "
          "| build per kind, relabel (ms) | catch-up after burst (s) | VmRSS / VmHWM (MiB) |")
    print("| " + " | ".join(["---"] * 13) + " |")
    for n in ns:
        r = measure(w, n)
        p50, p99, mx, k = r["lat"]
        print(f"| {n} | {r['load_s']:.1f} | {r['db_mib']:.1f} | {p50 * 1e3:.1f} | {p99 * 1e3:.1f} | {mx * 1e3:.1f} ({k}) "
              f"| {r['tput']:.3g} ({r['burst_n']}) | {r['lag_s'] * 1e3:.0f} ({r['lag_n']}) | {fmt_builds(r['add'], r['lag_s'])} "
              f"| {r['relabel_s'] * 1e3:.0f} | {fmt_builds(r['relabel'], r['relabel_s'])} | {r['catchup_s']:.2f} "
              f"| {r['rss'][0] / 1024:.0f} / {r['rss'][1] / 1024:.0f} |", flush=True)


if __name__ == "__main__":
    try:
        main()
    except Fail as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(1)
