#!/usr/bin/env python3
"""Peak memory of the daemon per request-body byte (the factor the memory
budget reserves, api/memory_budget.h): for each costly body format, a fresh
`verbd serve` gets one body of about SIZE bytes; the factor is (peak RSS
after - RSS before) / body size, peak RSS being VmHWM of /proc/<pid>/status.

Usage: tests/bench/body_memory.py [BUILD_DIR] [SIZE_MB]   (not run by ctest)
"""
import http.client, json, os, re, subprocess, sys, tempfile, time

build = sys.argv[1] if len(sys.argv) > 1 else "build"
size = int(float(sys.argv[2]) * (1 << 20)) if len(sys.argv) > 2 else 8 << 20
verbd = os.path.join(build, "server", "verbd")


def status_kib(pid, key):
    with open(f"/proc/{pid}/status") as f:
        return int(re.search(key + r":\s+(\d+)", f.read()).group(1))


def fluents(n):
    # Distinct propositions, one step apart: Allen pairs stay linear.
    return [{"p": f"Near(o{i},x)", "start": i * 5, "end": i * 5 + 1} for i in range(n)]


def fit(make):
    """The largest n whose body stays below `size` (doubling, then bisecting)."""
    lo, hi = 1, 2
    while len(make(hi)[0]) < size:
        lo, hi = hi, hi * 2
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if len(make(mid)[0]) < size else (lo, mid)
    return make(lo)


def json_demo(n):
    return json.dumps({"trace": {"fluents": fluents(n)}}).encode(), "application/json", "/v1/verbs/v/demonstrations"


def ndjson_demo(n):
    lines = [json.dumps({"format": "fluents"})] + [json.dumps(f) for f in fluents(n)]
    return ("\n".join(lines) + "\n").encode(), "application/x-ndjson", "/v1/verbs/v/demonstrations"


def lisp_import(n):
    eps, per = [], 1000
    for e in range(0, n, per):
        body = "\n".join(f'  ("Near(o{i},x)" {(i - e) * 5} {(i - e) * 5 + 1})' for i in range(e, min(n, e + per)))
        eps.append(f"({e // per + 1}\n (\n{body}\n ))")
    return ("\n".join(eps) + "\n").encode(), "text/plain", "/v1/verbs/v:import?label=neither"


def json_classify(n):
    return json.dumps({"trace": {"fluents": fluents(n)}}).encode(), "application/json", "/v1/classify"


def measure(name, make):
    body, ctype, path = fit(make)
    with tempfile.TemporaryDirectory() as d:
        p = subprocess.Popen([verbd, "serve", "--listen", "127.0.0.1:0", "--db", d + "/verbd.db",
                              "--log-level", "warn", "--memory-budget", "0"], stdout=subprocess.PIPE, text=True)
        try:
            port = int(re.search(r"127\.0\.0\.1:(\d+)", p.stdout.readline()).group(1))
            c = http.client.HTTPConnection("127.0.0.1", port, timeout=600)
            c.request("POST", "/v1/verbs", json.dumps({"name": "v", "roles": []}), {"Content-Type": "application/json"})
            c.getresponse().read()
            time.sleep(0.2)
            before = status_kib(p.pid, "VmRSS")
            t = time.time()
            c.request("POST", path, body, {"Content-Type": ctype})
            r = c.getresponse()
            r.read()
            peak = status_kib(p.pid, "VmHWM")
            factor = (peak - before) * 1024 / len(body)
            print(f"| {name} | {path.split('?')[0]} | {len(body) / 2**20:.1f} MiB | {r.status} | "
                  f"{(peak - before) / 1024:.0f} MiB | {factor:.1f}x | {time.time() - t:.1f} s |", flush=True)
        finally:
            p.terminate()
            p.wait()


print("| body | route | size | status | peak RSS growth | factor | time |")
print("|---|---|---|---|---|---|---|")
for name, make in [("JSON fluents", json_demo), ("NDJSON fluents", ndjson_demo), ("Kerr Lisp", lisp_import),
                   ("JSON classify", json_classify)]:
    measure(name, make)
