"""Server-Sent Events from verbd, resumed across dropped connections.

:class:`EventStream` iterates the events of one SSE route (a stream's
recognition events, an execution's job events, a verb's model-ready events)
as :class:`Event` values. When the connection drops (reset, cut mid-chunk, or
silent for ``read_timeout`` seconds: verbd sends a keep-alive comment every
~10 s), it reconnects with ``Last-Event-ID`` set to the last id it yielded,
and verbd resends from the event after it: no event is lost or repeated.
It stops when verbd ends the stream (the stream closed, the job finished, the
verb deleted); after ``max_reconnects`` reconnections in a row that brought
no event, it raises the last error. A reconnection answered 429 or 503 (the
event connections are taken: verbd frees a cut one only when it next writes
to it) waits ``Retry-After`` and tries again; every wait between connections
follows ``Transport.wait_before_retry`` (the server's ``Retry-After`` or
``retry:`` field, else exponential backoff with jitter, within
``max_retry_wait``; a 429/503 asking longer is raised); any other error answer (404:
the stream was closed meanwhile) is raised as ProblemError.

An EventStream is an iterator for one thread; ``close()`` (or leaving a
``with`` block) ends its connection.
"""

import http.client
import json
import time
from dataclasses import dataclass, field
from typing import Any, Optional

from .errors import ProblemError, TransportError
from .transport import problem_of, Response


@dataclass
class Event:
    """One SSE event: ``id`` (int, or None), ``event`` (its type, ``message`` by default) and
    ``data`` (parsed as JSON; the text itself when it is not JSON)."""

    id: Optional[int]
    event: str
    data: Any
    raw: str = field(default="", repr=False)


class EventParser:
    """Turns SSE text lines into Events (the WHATWG event-stream rules)."""

    def __init__(self):
        self._reset()
        self.retry_ms = None

    def _reset(self):
        self._data = []
        self._event = None
        self._id = None

    def feed(self, line):
        """Takes one line (without its end); returns an Event when the line ends one, else None."""
        if line == "":
            if not self._data and self._event is None and self._id is None:
                return None
            text = "\n".join(self._data)
            try:
                data = json.loads(text) if text else None
            except ValueError:
                data = text
            ev = Event(self._id, self._event or "message", data, text)
            self._reset()
            return ev
        if line.startswith(":"):
            return None
        name, _, value = line.partition(":")
        if value.startswith(" "):
            value = value[1:]
        if name == "data":
            self._data.append(value)
        elif name == "event":
            self._event = value
        elif name == "id":
            try:
                self._id = int(value)
            except ValueError:
                self._id = None
        elif name == "retry" and value.isdigit():
            self.retry_ms = int(value)
        return None


class EventStream:
    def __init__(self, transport, path, last_event_id=None, read_timeout=30.0, max_reconnects=5):
        self._t = transport
        self._path = path
        self.last_event_id = last_event_id
        self.read_timeout = read_timeout
        self.max_reconnects = max_reconnects
        #: event connections opened so far (1 + reconnections that were answered 200)
        self.connections = 0
        self._conn = None
        self._res = None
        self._buf = b""
        self._parser = EventParser()
        self._done = False
        self._failures = 0
        #: a time.monotonic() after which iteration raises TimeoutError (checked at each line:
        #: verbd sends a keep-alive comment every ~10 s), or None
        self.deadline = None

    def __iter__(self):
        return self

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        self._done = True
        self._drop()

    def _drop(self):
        if self._res is not None:
            self._res.close()
        if self._conn is not None:
            try:
                self._conn.close()
            except OSError:
                pass
        self._conn = None
        self._res = None

    def _open(self):
        extra = {"Accept": "text/event-stream"}
        if self.last_event_id is not None:
            extra["Last-Event-ID"] = str(self.last_event_id)
        url = self._t.url(self._path)
        self._t.notify("GET", url)
        conn = self._t.connection(self.read_timeout)
        conn.request("GET", url, headers=self._t.headers(extra))
        res = conn.getresponse()
        if res.status != 200:
            body = res.read()
            conn.close()
            raise problem_of(Response(res.status, {k.lower(): v for k, v in res.getheaders()}, body))
        self.connections += 1
        self._conn, self._res = conn, res
        self._buf = b""
        retry_ms = self._parser.retry_ms
        self._parser = EventParser()  # a half-read event of a dropped connection is discarded
        self._parser.retry_ms = retry_ms

    def _readline(self):
        """The next line with its end, or b"" when the server ended the stream (its last
        chunk). A cut connection raises (IncompleteRead or OSError): read1 reports a broken
        chunked body, where HTTPResponse.readline would take it for the end."""
        while True:
            at = self._buf.find(b"\n")
            if at >= 0:
                line, self._buf = self._buf[: at + 1], self._buf[at + 1:]
                return line
            data = self._res.read1(65536)
            if not data:
                if self._buf:
                    raise http.client.IncompleteRead(self._buf)  # ended inside a line
                if not self._res.chunked:
                    # verbd ends an event stream with the last chunk; an end without one is a
                    # cut (http.client even takes headers cut short for a whole head).
                    raise http.client.IncompleteRead(b"")
                return b""
            self._buf += data

    def __next__(self):
        while not self._done:
            if self.deadline is not None and time.monotonic() > self.deadline:
                self.close()
                raise TimeoutError(f"GET {self._path}: no end of the event stream before the deadline")
            try:
                if self._res is None:
                    self._open()
                line = self._readline()
            except ProblemError as e:
                # The event connections are taken (429, 503): wait as told, within bounds.
                self._drop()
                self._failures += 1
                wait = self._t.wait_before_retry(self._failures - 1, e.retry_after)
                if e.status not in (429, 503) or self._failures > self.max_reconnects or wait is None:
                    self._done = True
                    raise
                self._t.sleep(wait)
                continue
            except (OSError, http.client.HTTPException) as e:
                self._drop()
                self._failures += 1
                if self._failures > self.max_reconnects:
                    self._done = True
                    raise TransportError(f"GET {self._path}: the event stream failed {self._failures} times: {e!r}",
                                         e, self._failures) from e
                # The transport's rule: the stream's own "retry:" (the server's word, as
                # Retry-After is), else exponential backoff with jitter; within max_retry_wait.
                told = self._parser.retry_ms / 1000 if self._parser.retry_ms else None
                wait = self._t.wait_before_retry(self._failures - 1, told)
                self._t.sleep(self._t.max_retry_wait if wait is None else wait)
                continue
            if not line:  # the server ended the stream
                self.close()
                break
            ev = self._parser.feed(line.decode("utf-8").rstrip("\r\n"))
            if ev is not None:
                self._failures = 0
                if ev.id is not None:
                    self.last_event_id = ev.id
                return ev
        raise StopIteration
