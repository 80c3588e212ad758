"""The verbd_client tests against real daemons (tests/daemon.py), run by ctest.

Every method of Client is called against a running `verbd serve`, and the
OpenAPI document the daemon serves is checked against the client: a route
without a client method, or one the tests never call, fails
(RoutesTest). Errors are checked as the daemon's problem+json maps into
ProblemError; retries, lost answers and dropped event streams go through a
misbehaving proxy (tests/proxy.py).
"""

import inspect
import os
import re
import socket
import sys
import threading
import time
import tracemalloc
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [HERE, os.path.dirname(HERE)]

from daemon import Daemon, shared_data  # noqa: E402
from proxy import Proxy  # noqa: E402
from verbd_client import OPERATIONS, Client, ProblemError, TransportError, traces  # noqa: E402

# Every (method, path) the tests sent, for RoutesTest.
CALLED = set()


def recording(client):
    client.transport.on_request = lambda method, path: CALLED.add((method, path))
    return client


GO_STATES = [["InFrontOf(r2,home)"], ["InFrontOf(r2,home)", "DistanceDecreased(r2,home)"], ["Collision(r2,home)"]]
GO_BINDING = {"agent": "r2", "place": "home"}
OPEN_SCENE = {"verb": "go", "objects": [
    {"name": "person", "className": "agent", "x": 10, "y": 10},
    {"name": "place", "className": "obstacle", "x": 11.5, "y": 10, "radius": 0.5}]}
LISP = """(0
 (
  ("InFrontOf(wubble,box)" 0 2)
  ("Collision(wubble,box)" 2 3)
 )
)
(1
 (
  ("InFrontOf(wubble,box)" 0 3)
  ("Collision(wubble,box)" 3 4)
 )
)
"""


class DaemonCase(unittest.TestCase):
    daemon_args = ()

    @classmethod
    def setUpClass(cls):
        cls.daemon = Daemon(*cls.daemon_args)
        cls.client = recording(Client(cls.daemon.url))

    @classmethod
    def tearDownClass(cls):
        cls.daemon.stop()


class VerbsAndDemonstrationsTest(DaemonCase):
    def test_verbs(self):
        c = self.client
        v = c.create_verb("v-crud", ["agent", "place"])
        self.assertEqual((v.name, v.roles, v.demonstrations), ("v-crud", ["agent", "place"], 0))
        self.assertEqual(c.get_verb("v-crud").roles, ["agent", "place"])
        for i in range(3):
            c.create_verb(f"v-page{i}", ["agent"])
        names = [x.name for x in Client.iter_all(c.list_verbs, page_size=2)]
        self.assertEqual(names[-4:], ["v-crud", "v-page0", "v-page1", "v-page2"][-4:])
        first = c.list_verbs(page_size=2)
        self.assertEqual(len(first), 2)
        self.assertIsNotNone(first.next_page_token)
        c.delete_verb("v-page0")
        with self.assertRaises(ProblemError) as e:
            c.get_verb("v-page0")
        self.assertEqual(e.exception.status, 404)

    def test_demonstrations_in_every_format(self):
        c = self.client
        c.create_verb("go", ["agent", "place"])
        d1 = c.upload_demonstration("go", traces.states(GO_STATES), label="success", binding=GO_BINDING,
                                    scenario="s-1", wait=10)
        self.assertEqual((d1.verb, d1.label, d1.source, d1.trace_format, d1.steps), ("go", "success", "teacher",
                                                                                   "states", 3))
        self.assertFalse(d1.training.pending)
        self.assertEqual(d1.training.wait, "included")
        self.assertIn("signature", d1.models)
        d2 = c.upload_demonstration("go", traces.fluents([("InFrontOf(bb8,dock)", 0, 2), ("Collision(bb8,dock)", 2, 3)],
                                                         length=3), label="success", binding={"agent": "bb8", "place": "dock"})
        self.assertEqual(d2.trace_format, "fluents")
        d3 = c.upload_demonstration("go", traces.tracks(
            [("r2", "agent"), ("dock", "obstacle")],
            [[{"x": 3, "y": 1, "heading": 0, "vx": 1}, {"x": 5, "y": 1}],
             [{"x": 4, "y": 1, "heading": 0, "vx": 1}, {"x": 5, "y": 1}],
             [{"x": 4.6, "y": 1, "heading": 0}, {"x": 5, "y": 1}]]), label="success",
            binding={"agent": "r2", "place": "dock"}, source="robot")
        self.assertEqual((d3.trace_format, d3.source), ("tracks", "robot"))
        # NDJSON, each format, a list (resendable) or a generator.
        n1 = c.upload_demonstration_ndjson("go", "states", GO_STATES, binding=GO_BINDING)
        self.assertEqual((n1.trace_format, n1.steps, n1.label), ("states", 3, None))
        n2 = c.upload_demonstration_ndjson("go", "fluents", iter([("A(r2)", 0, 2), {"p": "B(r2)", "start": 1, "end": 3}]),
                                           length=4, binding={"agent": "r2"}, label="neither")
        self.assertEqual((n2.trace_format, n2.steps), ("fluents", 4))
        n3 = c.upload_demonstration_ndjson("go", "tracks", lambda: iter([[{"x": 3, "y": 1}, {"x": 5, "y": 1}],
                                                                         [{"x": 4.6, "y": 1}, {"x": 5, "y": 1}]]),
                                           objects=[("r2", "agent"), {"name": "dock", "className": "obstacle"}],
                                           binding={"agent": "r2", "place": "dock"})
        self.assertEqual(n3.trace_format, "tracks")
        got = c.get_demonstration(d1.id)
        self.assertEqual(got.trace, {"states": GO_STATES})
        self.assertEqual(got.scenario, "s-1")
        self.assertIsNone(got.states)
        # include="states": the relational states per step; a tracks trace also says each step's first frame.
        with_states = c.get_demonstration(d1.id, include="states")
        self.assertEqual((with_states.states, with_states.step_frames), (GO_STATES, None))
        tracked = c.get_demonstration(d3.id, include="states")
        self.assertEqual(len(tracked.states), tracked.steps)
        self.assertEqual(len(tracked.step_frames), tracked.steps)
        self.assertEqual(tracked.step_frames[0], 0)
        self.assertEqual(tracked.step_frames, sorted(tracked.step_frames))
        # The filters: by label (unlabelled: none), by source, both.
        listed = lambda **kw: [d.id for d in Client.iter_all(c.list_demonstrations, "go", **kw)]  # noqa: E731
        self.assertEqual(listed(label="success"), [d1.id, d2.id, d3.id])
        self.assertEqual(listed(label="unlabelled"), [n1.id, n3.id])
        self.assertEqual(listed(source="robot"), [d3.id])
        self.assertEqual(listed(label="success", source="teacher", page_size=1), [d1.id, d2.id])
        self.assertEqual(listed(label="violation"), [])
        with self.assertRaises(ProblemError) as e:
            c.list_demonstrations("go", label="great")
        self.assertEqual(e.exception.status, 422)
        # The verb's view: its demonstrations by label, its training state, its models' versions.
        v = c.get_verb("go")
        self.assertEqual((v.labels.success, v.labels.violation, v.labels.neither, v.labels.unlabelled), (3, 0, 1, 2))
        self.assertEqual(v.training.pending, v.training.changes > v.training.trained_through)
        self.assertGreaterEqual(v.training.trained_through, d1.training.change)
        self.assertIsInstance(v.models["signature"], int)
        self.assertEqual(c.list_verbs().items[[x.name for x in c.list_verbs()].index("go")].labels.success, 3)
        page = c.list_demonstrations("go", page_size=2)
        self.assertEqual([d.id for d in page], [d1.id, d2.id])
        ids = [d.id for d in Client.iter_all(c.list_demonstrations, "go", page_size=2)]
        self.assertEqual(ids, [d1.id, d2.id, d3.id, n1.id, n2.id, n3.id])
        relabelled = c.set_label(n1.id, "violation", wait=10)
        self.assertEqual(relabelled.label, "violation")
        self.assertFalse(relabelled.training.pending)
        self.assertEqual(c.set_label(n1.id, None).label, None)
        t = c.delete_demonstration(d2.id, wait="10s")
        self.assertGreater(t.change, 0)
        self.assertFalse(t.pending)
        self.assertEqual(t.wait, "included")
        with self.assertRaises(ProblemError) as e:
            c.get_demonstration(d2.id)
        self.assertEqual(e.exception.status, 404)

    def test_import_lisp(self):
        c = self.client
        c.create_verb("approach-inline", ["agent"])
        imp = c.import_lisp("approach-inline", LISP, binding={"agent": "wubble"}, label="success", wait=10)
        self.assertEqual(imp.imported, 2)
        self.assertEqual(len(imp.demonstrations), 2)
        self.assertFalse(imp.training.pending)
        data = shared_data()
        if data:
            c.create_verb("approach-file", ["agent"])
            with open(os.path.join(data, "kerr", "ww3d", "approach.lisp"), "rb") as f:
                imp = c.import_lisp("approach-file", f, binding="agent:wubble", source="teacher")
            self.assertGreaterEqual(imp.imported, 5)

    def test_models_classify_recognize(self):
        c = self.client
        c.create_verb("m-go", ["agent", "place"])
        c.upload_demonstration("m-go", traces.states(GO_STATES), label="success", binding=GO_BINDING, wait=10)
        m = c.get_model("m-go")
        self.assertEqual((m.kind, m.version, m.pending), ("signature", 1, False))
        self.assertEqual(m.model["format"], "verbd.signature/1")
        self.assertIsNone(c.get_model("m-go", etag=m.etag))  # 304: unchanged
        vf = c.get_model("m-go", "vfsm")
        self.assertEqual(vf.positive["machine"]["format"], "verbd.vfsm/1")
        self.assertTrue(c.get_model("m-go", "vfsm", format="dot").lstrip().startswith("digraph"))
        versions = c.list_model_versions("m-go", "vfsm-positive")
        self.assertEqual([v.version for v in versions], [1])
        with c.model_events("m-go") as events:
            ev = next(events)
        self.assertEqual((ev.event, ev.id, ev.data["verb"]), ("model-ready", 1, "m-go"))
        r = c.classify(traces.states([["InFrontOf(w,b)"], ["Collision(w,b)"]]), binding={"agent": "w", "place": "b"},
                       verbs=["m-go"], method="signature")
        self.assertEqual(r.ranking[0].verb, "m-go")
        self.assertLess(r.ranking[0].distance, 1)
        k = c.classify(traces.states([["InFrontOf(w,b)"], ["Collision(w,b)"]]), verbs=["m-go"], method="knn", k=1)
        self.assertEqual(k.method, "knn")
        rec = c.recognize(traces.states([["InFrontOf(w,b)"], ["InFrontOf(w,b)", "DistanceDecreased(w,b)"],
                                         ["Collision(w,b)"]]), verbs=["m-go"])
        self.assertEqual([(o.verb, o.binding, o.end) for o in rec.occurrences],
                         [("m-go", {"agent": "w", "place": "b"}, 2)])
        self.assertEqual(rec.steps, 3)


class StreamsTest(DaemonCase):
    # verbd notices a peer that left only when it next writes to it (an event, or the
    # keep-alive every ~10 s): until then a cut connection holds its slot. Room enough
    # here that the reconnections are not refused (429); the client would wait and retry.
    daemon_args = ("--max-event-connections", "32", "--max-event-connections-per-client", "32")

    def setUp(self):
        c = self.client
        if not any(v.name == "go" for v in c.list_verbs()):
            c.create_verb("go", ["agent", "place"])
            c.upload_demonstration("go", traces.states(GO_STATES), label="success", binding=GO_BINDING, wait=10)

    def fed_stream(self):
        c = self.client
        s = c.create_stream(verbs=["go"], binding={"agent": "r2"})
        self.assertEqual((s.verbs, s.binding, s.steps), (["go"], {"agent": "r2"}, 0))
        events = []
        for _ in range(4):  # four visits to home: several events, more bytes than one read
            events += c.post_states(s.id, [["InFrontOf(r2,home)"], ["InFrontOf(r2,home)", "DistanceDecreased(r2,home)"]]).events
            events += c.post_states(s.id, [["Collision(r2,home)"]]).events
        self.assertIn("accepted", [e.event for e in events])
        return s, events

    def test_stream_events(self):
        c = self.client
        s, posted = self.fed_stream()
        state = c.get_stream(s.id)
        self.assertEqual(state.steps, 12)
        self.assertEqual(state.last_event_id, posted[-1].id)
        with c.stream_events(s.id) as events:
            got = [next(events) for _ in posted]
        self.assertEqual([e.id for e in got], [e.id for e in posted])
        self.assertEqual([e.data for e in got], [e.raw for e in posted])
        with c.stream_events(s.id, last_event_id=3) as events:
            self.assertEqual(next(events).id, 4)
        c.close_stream(s.id)
        with self.assertRaises(ProblemError) as e:
            c.get_stream(s.id)
        self.assertEqual(e.exception.status, 404)

    def test_sse_resumes_with_last_event_id(self):
        s, posted = self.fed_stream()
        with self.client.stream_events(s.id) as events:
            unbroken = [next(events) for _ in posted]
        proxy = Proxy(self.daemon.port)
        try:
            # The first connections are cut inside the head, then inside events; one
            # reconnection is refused as verbd refuses one while its slots are taken.
            proxy.add(f"GET /v1/streams/{s.id}/events", "cut", after=120)
            proxy.add(f"GET /v1/streams/{s.id}/events", "status", status=429, headers={"Retry-After": "0"})
            proxy.add(f"GET /v1/streams/{s.id}/events", "cut", after=400)
            proxy.add(f"GET /v1/streams/{s.id}/events", "cut", after=700)
            c = Client(proxy.url)
            with c.stream_events(s.id) as events:
                resumed = [next(events) for _ in posted]
                self.assertEqual(events.connections, 4)
            self.assertEqual([(e.id, e.event, e.data) for e in resumed], [(e.id, e.event, e.data) for e in unbroken])
            # The reconnections asked for the events after the last one read.
            heads = [h for h in proxy.heads if "/events" in h.split("\r\n", 1)[0]]
            self.assertEqual(len(heads), 5)
            # Each reconnection after an event was read asks for the events after it.
            resumed_after = [int(m.group(1)) if m else None
                             for m in (re.search(r"(?i)\r\nLast-Event-ID: (\d+)", h) for h in heads)]
            self.assertIsNone(resumed_after[0])
            after = [x for x in resumed_after if x is not None]
            self.assertTrue(after and after == sorted(after) and after[-1] < posted[-1].id, resumed_after)
        finally:
            proxy.close()
        self.client.close_stream(s.id)

    def test_stream_ends_when_closed(self):
        c = self.client
        s = c.create_stream(verbs=["go"], binding={"agent": "r2"})
        c.post_states(s.id, [["InFrontOf(r2,home)"], ["Collision(r2,home)"]])
        events = c.stream_events(s.id)
        self.assertEqual(next(events).event, "started")
        threading.Timer(0.3, c.close_stream, (s.id,)).start()
        # The rest, then the end the server sends when the stream closes: no reconnection.
        self.assertEqual([e.event for e in events], ["accepted"])
        self.assertEqual(events.connections, 1)


class ScenariosAndExecutionsTest(DaemonCase):
    daemon_args = ("--workers", "1")

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        c = cls.client
        c.create_verb("go", ["agent", "place"])
        cls.set = c.create_scenarios([OPEN_SCENE], name="open")

    def test_scenarios(self):
        c = self.client
        self.assertEqual((self.set.name, self.set.count), ("open", 1))
        got = c.get_scenarios(self.set.id)
        self.assertEqual(got.scenarios[0]["objects"][0]["name"], "person")
        data = shared_data()
        if data:
            with open(os.path.join(data, "teacher", "ww2d", "go.yaml")) as f:
                y = c.create_scenarios(yaml=f.read(), verb="go", name="go-teacher")
            self.assertGreater(y.count, 1)
        ids = [s.id for s in Client.iter_all(c.list_scenarios, page_size=1)]
        self.assertIn(self.set.id, ids)
        with self.assertRaises(ProblemError) as e:
            c.create_scenarios(yaml="start: [", verb="go")
        self.assertEqual(e.exception.status, 400)

    def test_episode_execution_wait(self):
        c = self.client
        ep = c.create_episode("go", self.set.id, 0, iterations=50, seed=3, max_actions=12)
        self.assertTrue(ep.episode)
        seen = []
        done = c.wait(ep, timeout=120, on_event=seen.append)
        self.assertEqual(done.status, "succeeded")
        self.assertIsNotNone(done.demonstration)
        self.assertEqual(seen[0].event, "queued")
        self.assertEqual(seen[-1].event, "succeeded")
        labelled = c.auto_label(done.demonstration, wait=10)
        self.assertIn(labelled.label, ("success", "violation", "neither"))
        self.assertEqual(labelled.labelled_by, "validator")
        episodes = c.list_episodes("go")
        self.assertEqual([e.id for e in episodes], [ep.id])
        self.assertEqual(episodes.items[0].demonstration["label"], labelled.label)
        # An execution needs a Verb FSM: teach one success first.
        c.upload_demonstration("go", traces.states([["InFrontOf(person,place)"], ["Collision(person,place)"]]),
                               label="success", binding={"agent": "person", "place": "place"}, wait=10)
        job = c.create_execution("go", self.set.id, 0, iterations=50, seed=1, max_actions=12)
        self.assertIn(job.status, ("queued", "running"))
        # wait() through a proxy that cuts the first event connection mid-stream.
        proxy = Proxy(self.daemon.port)
        try:
            proxy.add(f"GET /v1/executions/{job.id}/events", "cut", after=120)  # inside the head
            proxy.add(f"GET /v1/executions/{job.id}/events", "cut", after=400)  # inside an event
            done = Client(proxy.url).wait(job.id, timeout=120)
        finally:
            proxy.close()
        self.assertTrue(done.finished)
        self.assertEqual(done.status, "succeeded")
        self.assertEqual(c.get_execution(job.id).label, done.label)
        self.assertIn(done.id, [e.id for e in c.list_executions()])
        with c.execution_events(job.id) as events:
            kinds = [e.event for e in events]
        self.assertEqual((kinds[0], kinds[-1]), ("queued", "succeeded"))
        self.assertIn(job.id, [e.id for e in c.list_executions(verb="go", status="succeeded")])
        with self.assertRaises(ProblemError) as e:
            c.cancel_execution(job.id)
        self.assertEqual(e.exception.status, 409)
        long = c.create_execution("go", self.set.id, 0, iterations=20000, max_actions=1000)  # minutes unless cancelled
        cancelled = c.cancel_execution(long.id)
        self.assertTrue(cancelled.cancel_requested or cancelled.status == "cancelled")
        self.assertEqual(c.wait(long.id, timeout=120).status, "cancelled")


class ErrorsTest(DaemonCase):
    def test_problem_fields(self):
        c = self.client
        c.create_verb("e-go", ["agent", "place"])
        with self.assertRaises(ProblemError) as e:
            c.upload_demonstration("e-go", traces.fluents([("A(r2)", 5, 2)]))
        p = e.exception
        self.assertEqual((p.status, p.problem, p.field), (422, "invalid-field", "trace.fluents[0].end"))
        self.assertEqual(p.title, "Unprocessable Content")
        self.assertIn("before start", p.detail)
        self.assertRegex(p.request_id, r"^[A-Za-z0-9._:-]+$")
        self.assertEqual(p.instance, "/v1/verbs/e-go/demonstrations")
        with self.assertRaises(ProblemError) as e:
            c.create_verb("e-go", ["agent"])
        self.assertEqual((e.exception.status, e.exception.field), (409, "name"))
        with self.assertRaises(ProblemError) as e:
            c.upload_demonstration("e-go", traces.states(GO_STATES), binding={"leader": "x"})
        self.assertEqual(e.exception.status, 422)
        self.assertIn("'leader' is not a role of verb 'e-go'", e.exception.detail)
        with self.assertRaises(ProblemError) as e:
            c.get_model("no-such-verb")
        self.assertEqual(e.exception.status, 404)
        with self.assertRaises(ProblemError) as e:
            c.classify(traces.states(GO_STATES), verbs=["e-go"])  # no model yet
        self.assertEqual(e.exception.status, 409)
        with self.assertRaises(ProblemError) as e:
            c.upload_demonstration_ndjson("e-go", "states", iter([["A(r2)"], "not a state"]))
        self.assertEqual(e.exception.status, 422)
        self.assertIsNotNone(e.exception.field)

    def test_operations(self):
        c = self.client
        self.assertTrue(c.livez().ok)
        r = c.readyz()
        self.assertEqual((r.ok, r.status), (True, "ready"))
        self.assertIn("verbd_http_requests_total", c.metrics())
        self.assertEqual(c.openapi()["openapi"][:2], "3.")

    def test_api_keys(self):
        keys = os.path.join(self.daemon.dir, "keys")
        with open(keys, "w") as f:
            f.write("read reader r-secret-0123456789\nwrite writer w-secret-0123456789\n")
        d = Daemon("--api-keys", keys)
        try:
            with self.assertRaises(ProblemError) as e:
                Client(d.url).list_verbs()
            self.assertEqual(e.exception.status, 401)
            with self.assertRaises(ProblemError) as e:
                Client(d.url, "r-secret-0123456789").create_verb("k", ["agent"])
            self.assertEqual(e.exception.status, 403)
            self.assertEqual(Client(d.url, "w-secret-0123456789").create_verb("k", ["agent"]).name, "k")
            self.assertEqual([v.name for v in Client(d.url, "r-secret-0123456789").list_verbs()], ["k"])
        finally:
            d.stop()


class RetriesTest(DaemonCase):
    def setUp(self):
        self.proxy = Proxy(self.daemon.port)
        self.client = Client(self.proxy.url, backoff=0.01)
        self.waits = []
        self.client.transport.sleep = lambda s: (self.waits.append(s), time.sleep(s))

    def tearDown(self):
        self.proxy.close()

    def posts(self, prefix):
        return [x for x in self.proxy.seen if x.startswith(prefix)]

    def test_lost_answer_of_a_create_is_not_created_twice(self):
        self.proxy.add("POST /v1/verbs ", "drop")
        v = self.client.create_verb("r-once", ["agent"])
        self.assertEqual(v.name, "r-once")
        self.assertEqual(len(self.posts("POST /v1/verbs ")), 2)  # the lost answer, then the replay
        self.assertEqual([x.name for x in Client(self.daemon.url).list_verbs() if x.name == "r-once"], ["r-once"])
        self.proxy.add("POST /v1/verbs/r-once/demonstrations", "drop")
        d = self.client.upload_demonstration("r-once", traces.states([["A(r2)"]]), binding={"agent": "r2"})
        self.assertEqual(len(self.posts("POST /v1/verbs/r-once/demonstrations")), 2)
        self.assertEqual([x.id for x in Client(self.daemon.url).list_demonstrations("r-once")], [d.id])
        # A streamed NDJSON body (a callable: it can be sent again) too.
        self.proxy.add("POST /v1/verbs/r-once/demonstrations", "drop")
        n = self.client.upload_demonstration_ndjson("r-once", "states", lambda: iter([["A(r2)"], ["B(r2)"]]),
                                                    binding={"agent": "r2"})
        self.assertEqual([x.id for x in Client(self.daemon.url).list_demonstrations("r-once")], [d.id, n.id])

    def test_unkeyed_post_is_not_retried_after_a_lost_answer(self):
        self.proxy.add("POST /v1/streams ", "drop")
        with self.assertRaises(TransportError):
            self.client.create_stream(verbs=[])
        self.assertEqual(len(self.posts("POST /v1/streams ")), 1)
        # A one-shot iterator cannot be sent again either.
        Client(self.daemon.url).create_verb("r-oneshot", ["agent"])
        self.proxy.add("POST /v1/verbs/r-oneshot/demonstrations", "drop")
        with self.assertRaises(TransportError):
            self.client.upload_demonstration_ndjson("r-oneshot", "states", iter([["A(r2)"]]))
        self.assertEqual(len(self.posts("POST /v1/verbs/r-oneshot/demonstrations")), 1)

    def test_retry_after_is_honoured_and_bounded(self):
        self.proxy.add("GET /v1/verbs", "status", status=503, headers={"Retry-After": "1"})
        self.proxy.add("GET /v1/verbs", "status", status=429, headers={"Retry-After": "0"})
        t0 = time.monotonic()
        self.client.list_verbs()
        self.assertGreaterEqual(time.monotonic() - t0, 1.0)
        self.assertEqual(self.waits, [1.0, 0.0])
        self.assertEqual(len(self.posts("GET /v1/verbs")), 3)
        # Longer than max_retry_wait (10 s): raised at once, not waited for.
        self.waits.clear()
        self.proxy.add("GET /v1/verbs", "status", status=503, headers={"Retry-After": "60"})
        with self.assertRaises(ProblemError) as e:
            self.client.list_verbs()
        self.assertEqual((e.exception.status, e.exception.retry_after), (503, 60.0))
        self.assertEqual(self.waits, [])
        # 502 is retried for a safe request, not for a DELETE (it may have been done).
        self.proxy.add("GET /v1/verbs", "status", status=502)
        self.client.list_verbs()
        self.proxy.add("DELETE /v1/verbs/x", "status", status=502)
        with self.assertRaises(ProblemError) as e:
            self.client.delete_verb("x")
        self.assertEqual(e.exception.status, 502)
        # Retries are bounded: 1 + retries attempts.
        self.proxy.add("GET /v1/verbs", "status", status=503, times=10, headers={"Retry-After": "0"})
        before = len(self.posts("GET /v1/verbs"))
        with self.assertRaises(ProblemError):
            self.client.list_verbs()
        self.assertEqual(len(self.posts("GET /v1/verbs")) - before, 4)

    def test_connection_refused(self):
        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        s.close()  # bound, never listening: connections to it are refused
        c = Client(f"http://127.0.0.1:{port}", retries=2, backoff=0.01)
        c.transport.sleep = self.waits.append
        with self.assertRaises(TransportError) as e:
            c.create_stream()  # nothing was sent: even an unkeyed POST may be tried again
        self.assertEqual(e.exception.attempts, 3)
        self.assertEqual(len(self.waits), 2)


class LongTraceTest(DaemonCase):
    def test_ndjson_upload_of_100000_steps_is_streamed(self):
        c = self.client
        c.create_verb("long", ["agent", "place"])
        n = 100000
        a, b = ["InFrontOf(r2,home)", "DistanceDecreased(r2,home)"], ["InFrontOf(r2,home)", "DistanceIncreased(r2,home)"]

        def steps():
            return (a if i % 2 == 0 else b for i in range(n))

        body_bytes = sum(len(x) for x in traces.ndjson_lines({"format": "states"}, steps(), "states"))
        tracemalloc.start()
        t0 = time.monotonic()
        d = c.upload_demonstration_ndjson("long", "states", steps(), binding=GO_BINDING)
        seconds = time.monotonic() - t0
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        self.assertEqual((d.steps, d.trace_format), (n, "states"))
        # Streamed: the client never held the body (~5 MB) whole.
        self.assertGreater(body_bytes, 4_000_000)
        self.assertLess(peak, body_bytes / 10)
        print(f"\nNDJSON upload of {n} steps ({body_bytes} bytes): {seconds:.2f} s, client peak {peak} bytes",
              file=sys.stderr)
        self.assertEqual(c.get_demonstration(d.id).steps, n)


class RoutesTest(unittest.TestCase):
    """Runs last (unittest orders classes by name within a module: R..., after the others
    when run by run_tests.py, which orders it last explicitly)."""

    @classmethod
    def setUpClass(cls):
        cls.daemon = Daemon()
        cls.doc = Client(cls.daemon.url).openapi()

    @classmethod
    def tearDownClass(cls):
        cls.daemon.stop()

    def operations(self):
        for path, item in self.doc["paths"].items():
            for method, op in item.items():
                if method != "parameters":
                    yield method.upper(), path, op.get("operationId")

    def test_every_route_has_a_client_method(self):
        ids = set()
        for method, path, op in self.operations():
            self.assertIsNotNone(op, f"{method} {path} has no operationId")
            ids.add(op)
            self.assertIn(op, OPERATIONS, f"{method} {path} ({op}) has no Client method: add one")
            self.assertTrue(callable(getattr(Client, OPERATIONS[op], None)), f"Client.{OPERATIONS[op]} is missing")
        self.assertEqual(set(OPERATIONS) - ids, set(), "OPERATIONS names routes the daemon no longer has")

    # Query parameters that another method sends (name → that Client method), or that a
    # method takes under another keyword (name → keyword).
    QUERY_ELSEWHERE = {("setLabel", "auto"): "auto_label"}
    QUERY_KEYWORD = {}

    def test_every_query_parameter_is_a_keyword(self):
        shared = self.doc.get("components", {}).get("parameters", {})

        def resolve(p):
            return shared[p["$ref"].rsplit("/", 1)[1]] if "$ref" in p else p

        missing = []
        for path, item in self.doc["paths"].items():
            for method, op in item.items():
                if method == "parameters":
                    continue
                op_id = op.get("operationId")
                name = OPERATIONS.get(op_id)
                if name is None:
                    continue  # test_every_route_has_a_client_method says so
                params = [resolve(p) for p in item.get("parameters", []) + op.get("parameters", [])]
                for q in (p["name"] for p in params if p["in"] == "query"):
                    other = self.QUERY_ELSEWHERE.get((op_id, q))
                    if other is not None:
                        self.assertTrue(callable(getattr(Client, other, None)), f"Client.{other} is missing")
                        continue
                    keyword = self.QUERY_KEYWORD.get((op_id, q), q)
                    if keyword not in inspect.signature(getattr(Client, name)).parameters:
                        missing.append(f"{method.upper()} {path} ?{q}: Client.{name} has no {keyword}=")
        self.assertEqual(missing, [], "query parameters the client cannot send")

    def test_every_route_was_called_by_the_tests(self):
        if not os.environ.get("VERBD_CLIENT_ALL_TESTS"):
            self.skipTest("only meaningful after the whole suite (run_tests.py sets VERBD_CLIENT_ALL_TESTS)")
        missing = []
        for method, path, op in self.operations():
            pattern = re.compile("^" + re.sub(r"\\\{[^}]+\\\}", "[^/:]+", re.escape(path)) + "$")
            if not any(m == method and pattern.match(p) for m, p in CALLED):
                missing.append(f"{method} {path} ({op})")
        self.assertEqual(missing, [], "routes no test calls")


if __name__ == "__main__":
    unittest.main()
