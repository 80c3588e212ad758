"""HTTP for verbd_client: one request, its retries and its body framing.

One connection per request (``http.client``), closed when the answer has been
read: verbd gives each keep-alive connection a worker thread, and ends a
connection after any chunked request anyway, so a client holding none idle is
the friendly choice. A body is bytes (sent with Content-Length) or a factory
of byte chunks (sent with ``Transfer-Encoding: chunked`` as the chunks come,
never held whole in memory).

Retries follow the retry class of the request:

- ``SAFE``: reads, PUTs, classify and recognize, and creating POSTs sent with
  an Idempotency-Key (verbd replays the first answer of a key, so a create
  retried after a lost answer is never made twice). Retried after a failed
  connection, a reset or timeout, and on 429, 502, 503 and 504.
- ``REFUSED_ONLY``: requests that are not safe to repeat (DELETE, opening a
  stream, posting stream states, cancel). Retried only when nothing can have
  happened: the connection could not be made, or verbd answered 429 or 503
  (it refused before acting).
- ``NEVER``.

A wait follows Retry-After when the answer has one (a longer Retry-After than
``max_retry_wait`` is not waited for: the error is raised), else an
exponential backoff from ``backoff`` seconds, capped at ``max_retry_wait``.

Thread-safety: a Transport holds no connection and no mutable state; one may
be shared by threads.
"""

import http.client
import json
import random
import time
import urllib.parse

from .errors import ProblemError, TransportError, parse_retry_after

SAFE = "safe"
REFUSED_ONLY = "refused-only"
NEVER = "never"

_TRANSIENT_STATUS = {SAFE: {429, 502, 503, 504}, REFUSED_ONLY: {429, 503}, NEVER: set()}


class Response:
    """A complete answer: ``status``, ``headers`` (lower-case names) and ``body`` bytes."""

    def __init__(self, status, headers, body):
        self.status = status
        self.headers = headers
        self.body = body

    def json(self):
        return json.loads(self.body) if self.body else None

    def text(self):
        return self.body.decode("utf-8")


class Transport:
    def __init__(self, base_url, api_key=None, timeout=60.0, retries=3, backoff=0.2, max_retry_wait=10.0,
                 user_agent="verbd_client/0.1"):
        parsed = urllib.parse.urlsplit(base_url if "://" in base_url else "http://" + base_url)
        if parsed.scheme not in ("http", "https"):
            raise ValueError(f"base_url must be http:// or https://, not {base_url!r}")
        self.scheme = parsed.scheme
        self.host = parsed.hostname or "127.0.0.1"
        self.port = parsed.port or (443 if parsed.scheme == "https" else 80)
        self.prefix = parsed.path.rstrip("/")
        self.api_key = api_key
        self.timeout = timeout
        self.retries = retries
        self.backoff = backoff
        self.max_retry_wait = max_retry_wait
        self.user_agent = user_agent
        # Sleeps between attempts; a test may replace it to record the waits.
        self.sleep = time.sleep
        # Called as on_request(method, path) before each attempt and each SSE connection
        # (path without the query): for logging or tracing.
        self.on_request = None

    # The parts shared with the SSE reader.

    def url(self, path, query=None):
        q = {k: _query_value(v) for k, v in (query or {}).items() if v is not None}
        return self.prefix + path + ("?" + urllib.parse.urlencode(q, safe=":,") if q else "")

    def connection(self, timeout=None):
        cls = http.client.HTTPSConnection if self.scheme == "https" else http.client.HTTPConnection
        return cls(self.host, self.port, timeout=self.timeout if timeout is None else timeout)

    def headers(self, extra=None):
        h = {"User-Agent": self.user_agent, "Accept": "application/json, application/problem+json"}
        if self.api_key:
            h["Authorization"] = f"Bearer {self.api_key}"
        h.update(extra or {})
        return h

    def notify(self, method, url):
        if self.on_request is not None:
            self.on_request(method, url.split("?", 1)[0][len(self.prefix):])

    def wait_before_retry(self, attempt, retry_after):
        """The seconds to wait before attempt+1, or None when not to retry (Retry-After too long)."""
        if retry_after is not None:
            return retry_after if retry_after <= self.max_retry_wait else None
        return min(self.max_retry_wait, self.backoff * (2 ** attempt) * (0.5 + random.random()))

    # One request.

    def request(self, method, path, *, query=None, body=None, chunks=None, replayable=True, headers=None,
                retry=SAFE, timeout=None):
        """Sends a request and returns its Response when the status is below 400.

        ``body``: bytes, or None. ``chunks``: a callable returning an iterable of
        bytes, sent chunked; it is called again for each retry, unless
        ``replayable`` is false: then no attempt follows one that began
        sending. Raises ProblemError for an error status, TransportError
        without an answer.
        """
        url = self.url(path, query)
        attempt = 0
        started = [False]
        if chunks is not None:
            factory = chunks

            def chunks():
                started[0] = True
                return factory()

        while True:
            try:
                res = self._once(method, url, body, chunks, self.headers(headers), timeout)
            except _NotConnected as e:
                # Nothing was sent: any request may be tried again.
                if attempt >= self.retries or retry == NEVER:
                    raise TransportError(f"{method} {url}: cannot connect to {self.host}:{self.port}: {e.cause}",
                                         e.cause, attempt + 1) from e.cause
                wait = self.wait_before_retry(attempt, None)
            except (OSError, http.client.HTTPException) as e:
                if attempt >= self.retries or retry != SAFE or (started[0] and not replayable):
                    raise TransportError(f"{method} {url}: no answer: {e!r}", e, attempt + 1) from e
                wait = self.wait_before_retry(attempt, None)
            else:
                if res.status < 400:
                    return res
                if started[0] and not replayable:
                    raise problem_of(res)
                if res.status not in _TRANSIENT_STATUS[retry] or attempt >= self.retries:
                    raise problem_of(res)
                wait = self.wait_before_retry(attempt, parse_retry_after(res.headers.get("retry-after")))
                if wait is None:
                    raise problem_of(res)
            self.sleep(wait)
            attempt += 1

    def _once(self, method, url, body, chunks, headers, timeout):
        self.notify(method, url)
        conn = self.connection(timeout)
        try:
            try:
                conn.connect()
            except OSError as e:
                raise _NotConnected(e) from e
            sent_error = None
            try:
                if chunks is not None:
                    conn.request(method, url, body=chunks(), headers=headers, encode_chunked=True)
                else:
                    if body is None and method in ("POST", "PUT"):
                        body = b""
                    conn.request(method, url, body=body, headers=headers)
            except (BrokenPipeError, ConnectionResetError) as e:
                # The server may have answered and closed before reading all of
                # the body (a refusal): its answer can still be read.
                sent_error = e
            try:
                r = conn.getresponse()
                data = r.read()
            except (OSError, http.client.HTTPException):
                if sent_error is not None:
                    raise sent_error
                raise
            return Response(r.status, {k.lower(): v for k, v in r.getheaders()}, data)
        finally:
            conn.close()


class _NotConnected(Exception):
    def __init__(self, cause):
        super().__init__(str(cause))
        self.cause = cause


def problem_of(res):
    """The ProblemError of an error Response."""
    try:
        body = json.loads(res.body) if res.body else {}
    except ValueError:
        body = {"detail": res.body.decode("utf-8", "replace")}
    if not isinstance(body, dict):
        body = {"detail": str(body)}
    body.setdefault("status", res.status)
    return ProblemError(res.status, body, res.headers)


def _query_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)

