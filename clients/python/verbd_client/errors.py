"""The exceptions of verbd_client.

Every error answer of verbd is an RFC 9457 ``application/problem+json``
document; the client raises it as :class:`ProblemError`, whose attributes are
the document's members. A request that got no answer (connection refused,
reset, timed out) after the client's retries raises :class:`TransportError`.
"""


class VerbdError(Exception):
    """Base class of the client's errors."""


class ProblemError(VerbdError):
    """An HTTP error answer of the daemon (status >= 400).

    Attributes: ``status`` (the HTTP status), ``type`` (a ``urn:verbd:problem:…``),
    ``title``, ``detail`` (what to do about it), ``field`` (the offending input,
    e.g. ``trace.fluents[0].end``, or None), ``instance`` (the request path),
    ``request_id`` (the X-Request-ID, for the daemon's log), ``retry_after``
    (seconds, from the Retry-After header, or None) and ``body`` (the whole
    problem document; for a non-JSON error body, ``{"detail": text}``).
    """

    def __init__(self, status, body, headers=None):
        body = body if isinstance(body, dict) else {"detail": str(body)}
        headers = headers or {}
        self.status = status
        self.body = body
        self.type = body.get("type")
        self.title = body.get("title")
        self.detail = body.get("detail")
        self.field = body.get("field")
        self.instance = body.get("instance")
        self.request_id = body.get("request_id") or headers.get("x-request-id")
        self.retry_after = parse_retry_after(headers.get("retry-after"))
        text = f"{status} {self.title or ''}: {self.detail or ''}".strip()
        if self.field:
            text += f" (field {self.field})"
        super().__init__(text)

    @property
    def problem(self):
        """The problem type without its ``urn:verbd:problem:`` prefix, e.g. ``invalid-field``."""
        t = self.type or ""
        return t.rsplit(":", 1)[-1] if t else None


class TransportError(VerbdError):
    """No HTTP answer: the connection failed, was reset, or timed out (after retries).

    ``cause`` is the last underlying exception; ``attempts`` how many were made.
    """

    def __init__(self, message, cause=None, attempts=1):
        super().__init__(message)
        self.cause = cause
        self.attempts = attempts


def parse_retry_after(value):
    """Seconds from a Retry-After header given in seconds; None when absent or not a number."""
    if value is None:
        return None
    try:
        return max(0.0, float(value))
    except ValueError:
        return None
