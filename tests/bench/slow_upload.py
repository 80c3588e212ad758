#!/usr/bin/env python3
# The check of the --request-timeout-seconds rule (NOTES, item 4): one body
# of SIZE bytes sent at RATE Mbit/s to a fresh `verbd serve` with default
# flags; prints how long it took and what the daemon answered (any answer
# but 408 or a closed connection means the deadline let it through; the
# body is not JSON, so 400 is the expected answer).
# Not a CI test; a figure for the notes.
# Usage: python3 tests/bench/slow_upload.py build/server/verbd [RATE=5] [SIZE=16777216]
import re, socket, subprocess, sys, tempfile, time
verbd = sys.argv[1]
rate = float(sys.argv[2]) if len(sys.argv) > 2 else 5.0
size = int(sys.argv[3]) if len(sys.argv) > 3 else 16 << 20
d = tempfile.mkdtemp()
p = subprocess.Popen([verbd, "serve", "--listen", "127.0.0.1:0", "--db", d + "/v.db", "--log-level", "error"],
                     stdout=subprocess.PIPE, text=True)
port = int(re.search(r":(\d+) ", p.stdout.readline()).group(1))
time.sleep(0.5)
s = socket.create_connection(("127.0.0.1", port))
t0 = time.time()
s.sendall(b"POST /v1/verbs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: %d\r\n\r\n" % size)
block = 64 << 10
sent = 0
try:
    while sent < size:
        n = min(block, size - sent)
        s.sendall(b"x" * n)
        sent += n
        ahead = sent * 8 / (rate * 1e6) - (time.time() - t0)  # pace to RATE
        if ahead > 0: time.sleep(ahead)
except OSError as e:
    print(f"send failed after {sent} bytes, {time.time() - t0:.1f} s: {e}")
s.settimeout(30)
try: ans = s.recv(300).split(b"\r\n")[0].decode()
except OSError as e: ans = str(e)
print(f"{sent} bytes at {rate} Mbit/s in {time.time() - t0:.1f} s; answer: {ans}")
p.terminate(); p.wait()
