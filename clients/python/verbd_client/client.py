"""Client: one method per route of verbd's REST API.

``Client(base_url, api_key=None)`` speaks HTTP to one verbd daemon with the
standard library only. Every method sends one request (retried on transient
failures, see transport.py), and returns a dataclass of models.py, or raises
ProblemError (an error answer: ``status``, ``title``, ``detail``, ``field``,
``request_id``) or TransportError (no answer). SSE routes return an
EventStream that resumes across dropped connections (sse.py); ``wait()``
follows an execution's events until it ends.

Creating POSTs (verbs, demonstrations, imports, scenario sets, executions,
episodes) carry an Idempotency-Key, a new random one per call unless the
caller gives ``idempotency_key``: a retry after a lost answer replays the
first answer instead of creating twice.

``OPERATIONS`` maps every operationId of /v1/openapi.json to the method that
calls it; the tests fail when the daemon documents a route missing here.

A Client holds no connection (one per request); it may be shared by threads.
"""

import json
import time
import urllib.parse
import uuid
from collections.abc import Sequence

from . import traces
from .errors import ProblemError
from .models import (Classification, Demonstration, Episode, Execution, Health, Import, Model, ModelVersion,
                     Page, Recognition, ScenarioSet, StatesResult, Stream, Training, Verb)
from .sse import EventStream
from .transport import NEVER, REFUSED_ONLY, SAFE, Transport

# operationId (api/openapi.cpp) -> Client method.
OPERATIONS = {
    "createVerb": "create_verb",
    "listVerbs": "list_verbs",
    "getVerb": "get_verb",
    "deleteVerb": "delete_verb",
    "listModelVersions": "list_model_versions",
    "getModel": "get_model",
    "modelEvents": "model_events",
    "createDemonstration": "upload_demonstration",  # and upload_demonstration_ndjson
    "listDemonstrations": "list_demonstrations",
    "importLisp": "import_lisp",
    "getDemonstration": "get_demonstration",
    "deleteDemonstration": "delete_demonstration",
    "setLabel": "set_label",  # and auto_label
    "classify": "classify",
    "recognize": "recognize",
    "createStream": "create_stream",
    "getStream": "get_stream",
    "closeStream": "close_stream",
    "postStates": "post_states",
    "streamEvents": "stream_events",
    "createScenarios": "create_scenarios",
    "listScenarios": "list_scenarios",
    "getScenarios": "get_scenarios",
    "createExecution": "create_execution",
    "createEpisode": "create_episode",
    "listEpisodes": "list_episodes",
    "listExecutions": "list_executions",
    "getExecution": "get_execution",
    "executionEvents": "execution_events",
    "cancelExecution": "cancel_execution",
    "openapi": "openapi",
    "livez": "livez",
    "readyz": "readyz",
    "metrics": "metrics",
}

_JSON = {"Content-Type": "application/json"}


def _seg(value):
    """A path segment: a verb name, a stream id, an integer id."""
    return urllib.parse.quote(str(value), safe="")


def _wait(value):
    """?wait= from seconds (a number) or a duration string (``10s``, ``500ms``)."""
    if value is None or isinstance(value, str):
        return value
    return f"{int(round(float(value) * 1000))}ms"


def _body(obj):
    return json.dumps(obj, separators=(",", ":"), ensure_ascii=False).encode("utf-8")


def _drop_none(d):
    return {k: v for k, v in d.items() if v is not None}


class Client:
    """A verbd client. ``base_url`` e.g. ``http://127.0.0.1:8080``; ``api_key`` a read or write
    key when the daemon runs with --api-keys. ``timeout``: seconds per socket operation;
    ``retries``: further attempts after a transient failure; ``max_retry_wait``: the longest
    wait between attempts (a longer Retry-After is not waited for)."""

    def __init__(self, base_url="http://127.0.0.1:8080", api_key=None, *, timeout=60.0, retries=3,
                 backoff=0.2, max_retry_wait=10.0):
        self.transport = Transport(base_url, api_key, timeout=timeout, retries=retries, backoff=backoff,
                                   max_retry_wait=max_retry_wait)

    # Plumbing.

    def _call(self, method, path, *, query=None, json_body=None, body=None, content_type=None, chunks=None,
              replayable=True, retry=SAFE, headers=None, idempotency_key=None, create=False):
        h = dict(headers or {})
        if json_body is not None:
            body = _body(json_body)
            h.update(_JSON)
        elif content_type is not None:
            h["Content-Type"] = content_type
        if create:
            h["Idempotency-Key"] = idempotency_key or uuid.uuid4().hex
        return self.transport.request(method, path, query=query, body=body, chunks=chunks, replayable=replayable,
                                      headers=h, retry=retry)

    def _page(self, res, key, cls):
        j = res.json()
        return Page([cls.from_json(x) for x in j.get(key, [])], j.get("next_page_token"), j)

    @staticmethod
    def iter_all(list_method, *args, **kwargs):
        """Yields every item of a list method over all its pages, e.g.
        ``Client.iter_all(c.list_demonstrations, "go")``."""
        token = None
        while True:
            page = list_method(*args, page_token=token, **kwargs)
            yield from page.items
            token = page.next_page_token
            if not token:
                return

    def events(self, path, last_event_id=None, read_timeout=30.0, max_reconnects=5):
        """An EventStream of any SSE path of the API."""
        return EventStream(self.transport, path, last_event_id, read_timeout=read_timeout,
                           max_reconnects=max_reconnects)

    # Verbs and models.

    def create_verb(self, name, roles=None, *, idempotency_key=None):
        """Creates a verb with ordered roles (409 when it exists)."""
        res = self._call("POST", "/v1/verbs", json_body=_drop_none({"name": name, "roles": roles}), create=True,
                         idempotency_key=idempotency_key)
        return Verb.from_json(res.json())

    def list_verbs(self, *, page_size=None, page_token=None):
        res = self._call("GET", "/v1/verbs", query={"page_size": page_size, "page_token": page_token})
        return self._page(res, "verbs", Verb)

    def get_verb(self, name):
        return Verb.from_json(self._call("GET", f"/v1/verbs/{_seg(name)}").json())

    def delete_verb(self, name):
        """Deletes the verb with its demonstrations and models."""
        self._call("DELETE", f"/v1/verbs/{_seg(name)}", retry=REFUSED_ONLY)

    def get_model(self, verb, kind=None, *, format=None, etag=None):
        """The verb's model (kind ``signature`` or ``vfsm``). ``format`` ``dot`` or ``svg`` (vfsm):
        the text. With ``etag`` (a Model's ``etag``): None when the model is unchanged (304)."""
        res = self._call("GET", f"/v1/verbs/{_seg(verb)}/model", query={"kind": kind, "format": format},
                         headers={"If-None-Match": etag} if etag else None)
        if res.status == 304:
            return None
        if format in ("dot", "svg"):
            return res.text()
        m = Model.from_json(res.json())
        m.etag = res.headers.get("etag")
        return m

    def list_model_versions(self, verb, kind=None, *, page_size=None, page_token=None):
        """The history of a model (kind ``signature``, ``vfsm-positive``, ``vfsm-negative``), oldest first."""
        res = self._call("GET", f"/v1/verbs/{_seg(verb)}/model/versions",
                         query={"kind": kind, "page_size": page_size, "page_token": page_token})
        return self._page(res, "versions", ModelVersion)

    def model_events(self, verb, *, last_event_id=None, read_timeout=30.0):
        """SSE ``model-ready`` events of a verb (id: trained_through); never ends by itself: close it."""
        return self.events(f"/v1/verbs/{_seg(verb)}/model/events", last_event_id, read_timeout)

    # Demonstrations.

    def upload_demonstration(self, verb, trace, *, label=None, source=None, binding=None, scenario=None,
                             wait=None, idempotency_key=None):
        """Uploads one demonstration. ``trace``: a dict from traces.states / fluents / tracks (or
        the same JSON). ``wait``: seconds (or ``"10s"``) to hold the answer until the models
        include it."""
        body = _drop_none({"trace": trace, "label": label, "source": source, "binding": binding,
                           "scenario": scenario})
        res = self._call("POST", f"/v1/verbs/{_seg(verb)}/demonstrations", query={"wait": _wait(wait)},
                         json_body=body, create=True, idempotency_key=idempotency_key)
        return Demonstration.from_json(res.json())

    def upload_demonstration_ndjson(self, verb, format, items, *, label=None, source=None, binding=None,
                                    scenario=None, length=None, objects=None, wait=None, idempotency_key=None,
                                    chunk_bytes=64 * 1024):
        """Uploads a long trace as NDJSON, streamed with chunked transfer encoding: the header,
        then one line per item (``format`` ``states``: a list of propositions; ``fluents``:
        ``(p, start, end)``; ``tracks``: a frame, with ``objects`` in the header), encoded as
        they are taken from ``items``, never all in memory. ``items`` may be a callable
        returning a fresh iterable (then a retry can resend it), a list, or a one-shot
        iterator (not resent: a failure after sending began is raised)."""
        header = _drop_none({"format": format, "label": label, "source": source, "binding": binding,
                             "scenario": scenario, "length": length,
                             "objects": [traces.track_object(o) for o in objects] if objects else None})
        if callable(items):
            make, replayable = items, True
        elif isinstance(items, Sequence):
            make, replayable = (lambda: items), True
        else:
            make, replayable = (lambda: items), False

        def chunks():
            return traces.batched(traces.ndjson_lines(header, make(), format), chunk_bytes)

        res = self._call("POST", f"/v1/verbs/{_seg(verb)}/demonstrations", query={"wait": _wait(wait)},
                         content_type="application/x-ndjson", chunks=chunks, replayable=replayable, create=True,
                         idempotency_key=idempotency_key)
        return Demonstration.from_json(res.json())

    def import_lisp(self, verb, lisp, *, label=None, source=None, binding=None, wait=None, idempotency_key=None):
        """Imports a Kerr Lisp fluent file (its text, bytes, or a binary file object): every
        episode one demonstration. ``binding``: {role: object}."""
        if hasattr(lisp, "read"):
            lisp = lisp.read()
        if isinstance(lisp, str):
            lisp = lisp.encode("utf-8")
        if isinstance(binding, dict):
            binding = ",".join(f"{r}:{o}" for r, o in binding.items())
        res = self._call("POST", f"/v1/verbs/{_seg(verb)}:import",
                         query={"label": label, "source": source, "binding": binding, "wait": _wait(wait)},
                         body=lisp, content_type="text/plain", create=True, idempotency_key=idempotency_key)
        return Import.from_json(res.json())

    def list_demonstrations(self, verb, *, label=None, source=None, page_size=None, page_token=None):
        """A page of the verb's demonstrations; ``label`` (success, violation, neither,
        unlabelled) and ``source`` (teacher, robot) keep only those."""
        res = self._call("GET", f"/v1/verbs/{_seg(verb)}/demonstrations",
                         query={"label": label, "source": source, "page_size": page_size, "page_token": page_token})
        return self._page(res, "demonstrations", Demonstration)

    def get_demonstration(self, id, *, include=None):
        """One demonstration with its trace as uploaded; ``include="states"`` adds ``states``
        (and ``step_frames`` for a tracks trace)."""
        return Demonstration.from_json(self._call("GET", f"/v1/demonstrations/{_seg(id)}",
                                                  query={"include": include}).json())

    def delete_demonstration(self, id, *, wait=None):
        """Deletes a demonstration; returns the Training state the daemon sends as headers."""
        res = self._call("DELETE", f"/v1/demonstrations/{_seg(id)}", query={"wait": _wait(wait)},
                         retry=REFUSED_ONLY)
        h = res.headers

        def num(name):
            return int(h[name]) if h.get(name, "").isdigit() else None

        raw = {"change": num("training-change"), "trained_through": num("training-trained-through"),
               "pending": h.get("training-pending") == "true" if "training-pending" in h else None,
               "wait": h.get("training-wait")}
        return Training.from_json(raw)

    def set_label(self, id, label, *, wait=None):
        """Relabels a demonstration: ``success``, ``violation``, ``neither``, or None (clears)."""
        res = self._call("PUT", f"/v1/demonstrations/{_seg(id)}/label", query={"wait": _wait(wait)},
                         json_body={"label": label})
        return Demonstration.from_json(res.json())

    def auto_label(self, id, *, wait=None):
        """Lets the verb's WW2D validator label the demonstration (PUT …/label?auto=true)."""
        res = self._call("PUT", f"/v1/demonstrations/{_seg(id)}/label", query={"auto": True, "wait": _wait(wait)})
        return Demonstration.from_json(res.json())

    # Classification and recognition.

    def classify(self, trace, *, verbs=None, method=None, binding=None, k=None):
        """Ranks verbs for a whole episode, best first (``method`` ``signature`` or ``knn``)."""
        body = _drop_none({"trace": trace, "verbs": verbs, "method": method, "binding": binding, "k": k})
        return Classification.from_json(self._call("POST", "/v1/classify", json_body=body).json())

    def recognize(self, trace, *, verbs=None, binding=None):
        """If and when verbs happened in a trace, and who did them."""
        body = _drop_none({"trace": trace, "verbs": verbs, "binding": binding})
        return Recognition.from_json(self._call("POST", "/v1/recognize", json_body=body).json())

    # Live recognition streams.

    def create_stream(self, *, verbs=None, binding=None):
        res = self._call("POST", "/v1/streams", json_body=_drop_none({"verbs": verbs, "binding": binding}),
                         retry=REFUSED_ONLY)
        return Stream.from_json(res.json())

    def get_stream(self, id):
        return Stream.from_json(self._call("GET", f"/v1/streams/{_seg(id)}").json())

    def close_stream(self, id):
        self._call("DELETE", f"/v1/streams/{_seg(id)}", retry=REFUSED_ONLY)

    def post_states(self, id, states):
        """Feeds the next states (a list of lists of propositions); returns the events they caused."""
        res = self._call("POST", f"/v1/streams/{_seg(id)}/states", json_body={"states": [traces.state(s) for s in states]},
                         retry=REFUSED_ONLY)
        return StatesResult.from_json(res.json())

    def stream_events(self, id, *, last_event_id=None, read_timeout=30.0):
        """The stream's events over SSE (Event.data: a StreamEvent's JSON); ends when it closes."""
        return self.events(f"/v1/streams/{_seg(id)}/events", last_event_id, read_timeout)

    # Scenario sets.

    def create_scenarios(self, scenarios=None, *, yaml=None, name=None, verb=None, idempotency_key=None):
        """Stores a scenario set: ``scenarios`` a list of JSON scenarios (SI units), or ``yaml``
        the text of a teacher file (``verb`` for its documents without one)."""
        if (scenarios is None) == (yaml is None):
            raise ValueError("give exactly one of scenarios or yaml")
        if yaml is not None:
            if hasattr(yaml, "read"):
                yaml = yaml.read()
            res = self._call("POST", "/v1/scenarios", query={"name": name, "verb": verb},
                             body=yaml.encode("utf-8") if isinstance(yaml, str) else yaml,
                             content_type="application/yaml", create=True, idempotency_key=idempotency_key)
        else:
            res = self._call("POST", "/v1/scenarios", json_body=_drop_none({"name": name, "scenarios": scenarios}),
                             create=True, idempotency_key=idempotency_key)
        return ScenarioSet.from_json(res.json())

    def list_scenarios(self, *, page_size=None, page_token=None):
        res = self._call("GET", "/v1/scenarios", query={"page_size": page_size, "page_token": page_token})
        return self._page(res, "scenario_sets", ScenarioSet)

    def get_scenarios(self, id):
        """A scenario set with its scenarios (JSON, SI units)."""
        return ScenarioSet.from_json(self._call("GET", f"/v1/scenarios/{_seg(id)}").json())

    # Executions and teaching episodes.

    def _job(self, path, scenario, index, binding, planner, iterations, seed, max_actions, threads,
             idempotency_key):
        body = _drop_none({"scenario": scenario, "index": index, "binding": binding, "planner": planner,
                           "iterations": iterations, "seed": seed, "max_actions": max_actions, "threads": threads})
        res = self._call("POST", path, json_body=body, create=True, idempotency_key=idempotency_key)
        return Execution.from_json(res.json())

    def create_execution(self, verb, scenario, index=None, *, binding=None, planner=None, iterations=None,
                         seed=None, max_actions=None, threads=None, idempotency_key=None):
        """Queues an execution job of the verb on scenario ``index`` of set ``scenario``; see wait()."""
        return self._job(f"/v1/verbs/{_seg(verb)}/executions", scenario, index, binding, planner, iterations, seed,
                         max_actions, threads, idempotency_key)

    def create_episode(self, verb, scenario, index=None, *, binding=None, planner=None, iterations=None,
                       seed=None, max_actions=None, threads=None, idempotency_key=None):
        """Queues a teaching episode (an execution, also on an empty model; its trace becomes a
        robot demonstration waiting for a label)."""
        return self._job(f"/v1/verbs/{_seg(verb)}/episodes", scenario, index, binding, planner, iterations, seed,
                         max_actions, threads, idempotency_key)

    def list_episodes(self, verb, *, page_size=None, page_token=None):
        res = self._call("GET", f"/v1/verbs/{_seg(verb)}/episodes",
                         query={"page_size": page_size, "page_token": page_token})
        return self._page(res, "episodes", Episode)

    def list_executions(self, *, verb=None, status=None, page_size=None, page_token=None):
        res = self._call("GET", "/v1/executions",
                         query={"verb": verb, "status": status, "page_size": page_size, "page_token": page_token})
        return self._page(res, "executions", Execution)

    def get_execution(self, id):
        return Execution.from_json(self._call("GET", f"/v1/executions/{_seg(id)}").json())

    def execution_events(self, id, *, last_event_id=None, read_timeout=30.0):
        """The job's events over SSE: queued, started, progress…, then the final one (its data the
        Execution); the stream ends after it."""
        return self.events(f"/v1/executions/{_seg(id)}/events", last_event_id, read_timeout)

    def cancel_execution(self, id):
        res = self._call("POST", f"/v1/executions/{_seg(id)}:cancel", retry=REFUSED_ONLY)
        return Execution.from_json(res.json())

    def wait(self, execution, *, timeout=None, on_event=None):
        """Follows a job's events until it finishes and returns the finished Execution.
        ``execution``: an Execution or its id; ``on_event(Event)`` sees every event;
        ``timeout`` seconds (checked at each event or keep-alive, ~10 s): TimeoutError.
        When the daemon no longer keeps the job's events (410), the job is read instead."""
        id = execution.id if isinstance(execution, Execution) else int(execution)
        deadline = None if timeout is None else time.monotonic() + timeout
        try:
            with self.execution_events(id) as events:
                events.deadline = deadline
                for ev in events:
                    if on_event is not None:
                        on_event(ev)
                    if ev.event in Execution.FINISHED and isinstance(ev.data, dict):
                        return Execution.from_json(ev.data)
        except ProblemError as e:
            if e.status != 410:
                raise
        job = self.get_execution(id)
        if not job.finished:
            raise TimeoutError(f"execution {id} is {job.status}")
        return job

    # Operations.

    def openapi(self):
        """The OpenAPI 3 document of the daemon's routes."""
        return self._call("GET", "/v1/openapi.json").json()

    def _health(self, path):
        try:
            res = self._call("GET", path, retry=NEVER)
            h = Health.from_json(res.json() or {})
            h.ok = True
        except ProblemError as e:
            if e.status != 503:
                raise
            h = Health.from_json(e.body)
            h.ok = False
        return h

    def livez(self):
        return self._health("/livez")

    def readyz(self):
        """Health.ok: the daemon takes traffic (ready or degraded); a 503 (draining, not ready)
        is ok=False, not an exception."""
        return self._health("/readyz")

    def metrics(self):
        """The Prometheus text of /metrics."""
        return self._call("GET", "/metrics").text()
