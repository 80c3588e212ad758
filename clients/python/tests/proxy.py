"""A TCP proxy in front of a daemon that misbehaves on purpose, once per rule.

Each rule matches a request by the start of its request line (e.g.
``POST /v1/verbs ``) and applies to the next ``times`` matching connections:

- ``drop``: the request reaches the daemon, which acts and answers; the
  answer is thrown away and the client's connection closed (a lost answer);
- ``status``: the proxy answers itself with that status and headers (the
  daemon never sees the request);
- ``cut``: the answer is passed through for ``after`` bytes, then both
  connections are closed (a connection dropped mid-stream).

``seen`` lists the request lines of every connection, in order, and ``heads``
the first bytes of each request (line and headers, as far as read at once).
"""

import socket
import threading
import time


class Rule:
    def __init__(self, prefix, action, times=1, after=0, status=503, headers=None):
        self.prefix = prefix.encode()
        self.action = action
        self.times = times
        self.after = after
        self.status = status
        self.headers = headers or {}


class Proxy:
    def __init__(self, upstream_port):
        self.upstream = ("127.0.0.1", upstream_port)
        self.rules = []
        self.seen = []
        self.heads = []
        self._lock = threading.Lock()
        self._sock = socket.socket()
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._sock.bind(("127.0.0.1", 0))
        self._sock.listen(64)
        self.port = self._sock.getsockname()[1]
        self.url = f"http://127.0.0.1:{self.port}"
        self._closed = False
        threading.Thread(target=self._accept, daemon=True).start()

    def add(self, *args, **kwargs):
        with self._lock:
            self.rules.append(Rule(*args, **kwargs))

    def close(self):
        self._closed = True
        try:
            self._sock.shutdown(socket.SHUT_RDWR)  # wakes the accept() of the other thread
        except OSError:
            pass
        self._sock.close()

    def _take_rule(self, head):
        line = head.split(b"\r\n", 1)[0]
        with self._lock:
            self.seen.append(line.decode("latin-1"))
            self.heads.append(head.decode("latin-1"))
            for r in self.rules:
                if r.times > 0 and line.startswith(r.prefix):
                    r.times -= 1
                    return r
        return None

    def _accept(self):
        while not self._closed:
            try:
                client, _ = self._sock.accept()
            except OSError:
                return
            threading.Thread(target=self._serve, args=(client,), daemon=True).start()

    def _serve(self, client):
        head = b""
        try:
            while b"\r\n\r\n" not in head:
                data = client.recv(65536)
                if not data:
                    client.close()
                    return
                head += data
            rule = self._take_rule(head)
            if rule is not None and rule.action == "status":
                self._answer(client, head, rule)
                return
            up = socket.create_connection(self.upstream)
            up.sendall(head)
            threading.Thread(target=self._pump, args=(client, up), daemon=True).start()
            self._pump_back(up, client, rule)
        except OSError:
            client.close()

    def _answer(self, client, head, rule):
        # Read the rest of the request head (a small body may follow; it is left unread).
        client.settimeout(0.2)
        try:
            while b"\r\n\r\n" not in head:
                data = client.recv(65536)
                if not data:
                    break
                head += data
        except OSError:
            pass
        body = b'{"type":"urn:verbd:problem:test","title":"Service Unavailable","status":%d,"detail":"a proxy refusal"}' % rule.status
        lines = [f"HTTP/1.1 {rule.status} Refused", "Content-Type: application/problem+json",
                 f"Content-Length: {len(body)}", "Connection: close"]
        lines += [f"{k}: {v}" for k, v in rule.headers.items()]
        client.sendall(("\r\n".join(lines) + "\r\n\r\n").encode() + body)
        client.close()

    @staticmethod
    def _pump(src, dst):
        try:
            while True:
                data = src.recv(65536)
                if not data:
                    break
                dst.sendall(data)
        except OSError:
            pass
        try:
            dst.shutdown(socket.SHUT_WR)
        except OSError:
            pass

    def _pump_back(self, up, client, rule):
        sent = 0
        try:
            while True:
                data = up.recv(65536)
                if not data:
                    break
                if rule is not None and rule.action == "drop":
                    time.sleep(0.1)  # let the whole answer arrive, then lose it
                    break
                if rule is not None and rule.action == "cut" and sent + len(data) >= rule.after:
                    client.sendall(data[: max(0, rule.after - sent)])
                    break
                client.sendall(data)
                sent += len(data)
        except OSError:
            pass
        for s in (client, up):
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            s.close()
