"""Traces as verbd takes them, and their NDJSON lines.

A trace is one of three JSON shapes (README, REST API, Traces):

- ``states(steps)``: the true propositions at each step, e.g.
  ``states([["InFrontOf(r2,home)"], ["Collision(r2,home)"]])``;
- ``fluents(intervals, length=None)``: half-open ``[start, end)`` intervals,
  each a ``(p, start, end)`` tuple or a ``{"p", "start", "end"}`` dict;
- ``tracks(objects, frames)``: raw object states in SI units; ``objects`` are
  ``{"name", "className", "radius"?}`` dicts (or ``(name, className)``
  tuples), each frame one ``{"x", "y", "heading"?, "vx"?, "vy"?, "omega"?}``
  per object, in object order.

``ndjson_lines`` turns a header and an iterable of items (states, fluents or
frames) into NDJSON lines lazily, and ``batched`` groups lines into chunks of
about ``size`` bytes for a chunked upload: a trace of any length is sent
without being held in memory.
"""

import json

_COMPACT = {"separators": (",", ":"), "ensure_ascii": False}


def state(props):
    """One state as JSON: a list (or tuple) as given, a set sorted; anything else as is."""
    if isinstance(props, (set, frozenset)):
        return sorted(props)
    return list(props) if isinstance(props, tuple) else props


def states(steps):
    return {"states": [state(s) for s in steps]}


def fluent(item):
    if isinstance(item, dict):
        return item
    p, start, end = item
    return {"p": p, "start": start, "end": end}


def fluents(intervals, length=None):
    out = {"fluents": [fluent(i) for i in intervals]}
    if length is not None:
        out["length"] = length
    return out


def track_object(item):
    if isinstance(item, dict):
        return item
    name, class_name, *radius = item
    out = {"name": name, "className": class_name}
    if radius:
        out["radius"] = radius[0]
    return out


def tracks(objects, frames):
    return {"tracks": {"objects": [track_object(o) for o in objects], "frames": [list(f) for f in frames]}}


def ndjson_lines(header, items, format):
    """Yields the header line, then one line per item, each as UTF-8 bytes ending in a newline."""
    yield (json.dumps(header, **_COMPACT) + "\n").encode("utf-8")
    for item in items:
        if format == "fluents":
            item = fluent(item)
        elif format == "states":
            item = state(item)
        yield (json.dumps(item, **_COMPACT) + "\n").encode("utf-8")


def batched(lines, size=64 * 1024):
    """Joins byte lines into chunks of at least ``size`` bytes (the last one may be smaller)."""
    buf, n = [], 0
    for line in lines:
        buf.append(line)
        n += len(line)
        if n >= size:
            yield b"".join(buf)
            buf, n = [], 0
    if buf:
        yield b"".join(buf)
