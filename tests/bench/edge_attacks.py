#!/usr/bin/env python3
# The hostile requests of issue #17 findings 3 and 4 against a fresh `verbd
# serve` (default flags, a temporary database): prints what each one sent,
# the answer, and the daemon's VmRSS / VmHWM (peak) in MiB after it.
# Not a CI test (tests/integration/edge_test.cpp is); a figure for the notes.
# Usage: python3 tests/bench/edge_attacks.py build/server/verbd
import re, shutil, socket, subprocess, sys, tempfile, time
verbd = sys.argv[1]
d = tempfile.mkdtemp()
p = subprocess.Popen([verbd, "serve", "--listen", "127.0.0.1:0", "--db", d + "/v.db", "--log-level", "error"], stdout=subprocess.PIPE, text=True)
port = int(re.search(r":(\d+) ", p.stdout.readline()).group(1))
def mem():
    s = open(f"/proc/{p.pid}/status").read()
    return {k: int(re.search(k + r":\s+(\d+)", s).group(1)) // 1024 for k in ("VmRSS", "VmHWM")}
def flood(head, filler, total):
    s = socket.create_connection(("127.0.0.1", port)); s.sendall(head); sent = len(head); t = time.time()
    s.setblocking(False)
    try:
        while sent < total:
            try:
                if s.recv(1, socket.MSG_PEEK): break
            except BlockingIOError: pass
            s.setblocking(True); s.sendall(filler); s.setblocking(False); sent += len(filler)
    except OSError: pass
    s.setblocking(True); s.settimeout(30)
    try: ans = s.recv(200).split(b"\r\n")[0].decode()
    except OSError as e: ans = str(e)
    return f"sent {sent >> 20} MiB in {time.time()-t:.1f} s, answer: {ans}"
time.sleep(0.5)
print("start", mem())
print("300 MiB request line:", flood(b"GET /", b"a" * 65536, 300 << 20), mem())
line = b"X-Filler: " + b"b" * 8000 + b"\r\n"
print("40000 header lines of 8 KB:", flood(b"GET /livez HTTP/1.1\r\n", line, 40000 * len(line)), mem())
chunk = b"10000\r\n" + b"c" * 0x10000 + b"\r\n"
print("PRI + Chunked 400 MiB:", flood(b"PRI /v1/verbs HTTP/1.1\r\nTransfer-Encoding: Chunked\r\n\r\n", chunk, 400 << 20), mem())
s = socket.create_connection(("127.0.0.1", port))
s.sendall(b"GET /v1/openapi.json HTTP/1.1\r\nConnection: close\r\nRange: bytes=0-" + b",0-" * 2699 + b"\r\n\r\n")
n = 0; t = time.time()
while True:
    b = s.recv(1 << 20)
    if not b: break
    n += len(b)
print(f"Range with 2700 ranges on /v1/openapi.json: {n} bytes in {time.time()-t:.1f} s", mem())
def livez_with_slow(n, wait=1.0):
    slow = []
    for _ in range(n):
        c = socket.create_connection(("127.0.0.1", port)); c.sendall(b"GET /livez HTTP/1.1\r\nX-Slow: "); slow.append(c)
    time.sleep(wait)
    for c in slow:
        try: c.sendall(b"a")
        except OSError: pass
    t = time.time()
    c = socket.create_connection(("127.0.0.1", port)); c.settimeout(25)
    c.sendall(b"GET /livez HTTP/1.1\r\nConnection: close\r\n\r\n")
    try: ans = c.recv(200).split(b"\r\n")[0].decode()
    except OSError as e: ans = str(e)
    for c in slow: c.close()
    return f"/livez answered '{ans}' after {time.time()-t:.2f} s"
print("16 slow senders:", livez_with_slow(16))
print("100 slow senders:", livez_with_slow(100))
p.terminate(); p.wait()
shutil.rmtree(d)
