"""The client's parts that need no daemon: the SSE parser, the retry waits, the
NDJSON lines and their chunks, problem documents that are not JSON."""

import http.server
import json
import os
import sys
import threading
import unittest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from verbd_client import ProblemError, traces  # noqa: E402
from verbd_client.sse import EventParser, EventStream  # noqa: E402
from verbd_client.transport import Response, Transport, problem_of  # noqa: E402


def parse(text):
    p = EventParser()
    out = [p.feed(line) for line in text.split("\n")]
    return [e for e in out if e is not None], p


class EventParserTest(unittest.TestCase):
    def test_fields(self):
        events, _ = parse('id: 3\nevent: accepted\ndata: {"verb": "go"}\n\n')
        self.assertEqual([(e.id, e.event, e.data) for e in events], [(3, "accepted", {"verb": "go"})])

    def test_comments_multiline_data_text_and_retry(self):
        events, p = parse(": keep-alive\n\ndata:first\ndata: second\n\nretry: 1500\nid: x\ndata: [1,\ndata: 2]\n\n")
        self.assertEqual([(e.id, e.event, e.data) for e in events],
                         [(None, "message", "first\nsecond"), (None, "message", [1, 2])])
        self.assertEqual(p.retry_ms, 1500)


class RetryWaitTest(unittest.TestCase):
    def test_retry_after_within_the_bound_and_backoff(self):
        t = Transport("http://127.0.0.1:1", backoff=0.2, max_retry_wait=10)
        self.assertEqual(t.wait_before_retry(0, 3.0), 3.0)
        self.assertIsNone(t.wait_before_retry(0, 11.0))
        waits = [t.wait_before_retry(a, None) for a in range(10)]
        self.assertTrue(all(0.1 <= w <= 10 for w in waits), waits)
        self.assertEqual(waits[-1], 10)  # 0.2 * 2^9 * jitter >= 51 s, capped

    def test_base_url(self):
        t = Transport("localhost:8080/prefix/")
        self.assertEqual((t.scheme, t.host, t.port, t.url("/v1/verbs", {"a": None, "b": True})),
                         ("http", "localhost", 8080, "/prefix/v1/verbs?b=true"))
        with self.assertRaises(ValueError):
            Transport("ftp://x")


class EventStreamWaitTest(unittest.TestCase):
    """The waits between event connections follow Transport.wait_before_retry: a 503's
    Retry-After, then exponential backoff (with jitter) after connections cut short."""

    def test_waits_follow_the_transport_rule(self):
        answers = [
            b"HTTP/1.1 503 Service Unavailable\r\nRetry-After: 2\r\nContent-Type: application/problem+json\r\n"
            b"Content-Length: 2\r\nConnection: close\r\n\r\n{}",
            b"HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nTransfer-Encoding: chunked\r\n\r\n"
            b"f\r\nid: 1\ndata: 1\n\n\r\n",  # cut: no last chunk
            b"HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nTransfer-Encoding: chunked\r\n\r\n",  # cut
            b"HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nTransfer-Encoding: chunked\r\n\r\n"
            b"f\r\nid: 2\ndata: 2\n\n\r\n0\r\n\r\n",
        ]
        seen = []

        class Handler(http.server.BaseHTTPRequestHandler):
            def do_GET(self):
                seen.append(self.headers.get("Last-Event-ID"))
                self.wfile.write(answers[len(seen) - 1])
                self.wfile.flush()
                self.close_connection = True

            def log_message(self, *args):
                pass

        server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        try:
            t = Transport(f"http://127.0.0.1:{server.server_port}", backoff=1.0, max_retry_wait=10)
            waits = []
            t.sleep = waits.append
            with EventStream(t, "/v1/events", read_timeout=5) as s:
                self.assertEqual([e.data for e in s], [1, 2])
        finally:
            server.shutdown()
            server.server_close()
        self.assertEqual(seen, [None, None, "1", "1"])
        self.assertEqual(len(waits), 3, waits)
        self.assertEqual(waits[0], 2.0)                 # Retry-After
        self.assertTrue(0.5 <= waits[1] <= 1.5, waits)  # backoff * 2^0 * jitter
        self.assertTrue(1.0 <= waits[2] <= 3.0, waits)  # backoff * 2^1 * jitter


class NdjsonTest(unittest.TestCase):
    def test_lines_and_chunks(self):
        items = [("A(r2)", 0, 2), {"p": "B(r2)", "start": 1, "end": 3}]
        lines = list(traces.ndjson_lines({"format": "fluents", "length": 3}, items, "fluents"))
        self.assertEqual([json.loads(x) for x in lines], [{"format": "fluents", "length": 3},
                                                          {"p": "A(r2)", "start": 0, "end": 2},
                                                          {"p": "B(r2)", "start": 1, "end": 3}])
        many = list(traces.ndjson_lines({"format": "states"}, (["A(r2)", "B(r2)"] for _ in range(1000)), "states"))
        chunks = list(traces.batched(iter(many), 1000))
        self.assertEqual(b"".join(chunks), b"".join(many))
        self.assertTrue(all(len(c) >= 1000 for c in chunks[:-1]))
        self.assertEqual(list(traces.ndjson_lines({}, [{"x", "a"}, ("b",)], "states"))[1:], [b'["a","x"]\n', b'["b"]\n'])


class ProblemTest(unittest.TestCase):
    def test_not_json(self):
        p = problem_of(Response(502, {"retry-after": "2", "x-request-id": "r-1"}, b"<html>bad gateway</html>"))
        self.assertIsInstance(p, ProblemError)
        self.assertEqual((p.status, p.detail, p.retry_after, p.request_id), (502, "<html>bad gateway</html>", 2.0, "r-1"))


if __name__ == "__main__":
    unittest.main()
