#!/usr/bin/env python3
# What one held connection costs `verbd serve` in resident memory: the
# figure the rule for the default of --http-threads needs (NOTES, item 4).
# Starts a daemon with THREADS threads and a long request deadline, holds
# HELD connections that each trickle a request head (a byte a second, so
# every one holds its thread), and prints VmRSS before and while they are
# held, and the difference per connection; then the same idle daemon with 8
# threads, for what an idle pool thread costs (the pool starts all its
# threads at once). Also: the time a 16 MiB body
# takes at RATE Mbit/s (the arithmetic of the --request-timeout-seconds rule).
# Not a CI test; a figure for the notes.
# Usage: python3 tests/bench/connection_cost.py build/server/verbd [THREADS=512] [HELD=500] [HEAD_BYTES=0]
import re, socket, subprocess, sys, tempfile, time
verbd = sys.argv[1]
threads = int(sys.argv[2]) if len(sys.argv) > 2 else 512
held_n = int(sys.argv[3]) if len(sys.argv) > 3 else 500
# HEAD_BYTES > 0: each held connection first sends about that many bytes of
# header lines (90 lines; keep it under --max-header-bytes, 64 KiB), the most a
# slow client can make the daemon hold before its deadline.
head_bytes = int(sys.argv[4]) if len(sys.argv) > 4 else 0
filler = b"".join(b"X-F%d: %s\r\n" % (i, b"f" * max(1, head_bytes // 90 - 10)) for i in range(90)) if head_bytes else b"" 
def start(threads):
  d = tempfile.mkdtemp()
  p = subprocess.Popen([verbd, "serve", "--listen", "127.0.0.1:0", "--db", d + "/v.db", "--log-level", "error",
                      "--http-threads", str(threads), "--request-timeout-seconds", "600"],
                     stdout=subprocess.PIPE, text=True)
  return p, int(re.search(r":(\d+) ", p.stdout.readline()).group(1))
p, port = start(threads)
def rss_kib():
    return int(re.search(r"VmRSS:\s+(\d+)", open(f"/proc/{p.pid}/status").read()).group(1))
def threads_now():
    return int(re.search(r"Threads:\s+(\d+)", open(f"/proc/{p.pid}/status").read()).group(1))
time.sleep(1.0)
# One ordinary request first, so that lazily allocated state is in the baseline.
c = socket.create_connection(("127.0.0.1", port)); c.sendall(b"GET /livez HTTP/1.1\r\nConnection: close\r\n\r\n"); c.recv(4096); c.close()
time.sleep(0.5)
before = rss_kib()
held = []
for _ in range(held_n):
    s = socket.create_connection(("127.0.0.1", port)); s.sendall(b"GET /livez HTTP/1.1\r\n" + filler + b"X-Slow: "); held.append(s)
for _ in range(4):  # a byte a second: within the 10 s read timeout, every connection stays held
    time.sleep(1.0)
    for s in held: s.sendall(b"a")
during = rss_kib()
refused = 0
for s in held:
    s.setblocking(False)
    try:
        if s.recv(1, socket.MSG_PEEK): refused += 1
    except BlockingIOError: pass
print(f"threads {threads} (+4 event), held {held_n} connections with {len(filler)} bytes of headers each ({refused} answered at once, i.e. refused), "
      f"daemon threads {threads_now()}")
print(f"VmRSS before {before} KiB, while held {during} KiB: {(during - before) / max(1, held_n - refused):.1f} KiB per held connection")
for s in held: s.close()
p.terminate(); p.wait()
small, _ = start(8)
time.sleep(1.0)
idle_small = int(re.search(r"VmRSS:\s+(\d+)", open(f"/proc/{small.pid}/status").read()).group(1))
small.terminate(); small.wait()
print(f"idle VmRSS with 8 threads {idle_small} KiB, with {threads} {before} KiB: "
      f"{(before - idle_small) / (threads - 8):.1f} KiB per idle pool thread")
for rate in (5, 10):
    print(f"16 MiB at {rate} Mbit/s: {16 * 1024 * 1024 * 8 / (rate * 1e6):.1f} s")
