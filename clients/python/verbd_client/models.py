"""The typed results of verbd_client: one dataclass per kind of answer.

Each is built from the daemon's JSON by ``from_json``: the members the API
documents become attributes (absent ones stay None), nested objects become
their dataclasses, and ``raw`` keeps the whole JSON object, so a member a
newer daemon adds is never lost. Plain data, no connection: safe to share.
"""

from dataclasses import dataclass, field, fields
from typing import Any, Dict, Generic, List, Optional, TypeVar

T = TypeVar("T")


def _one(cls):
    return lambda v: cls.from_json(v)


def _many(cls):
    return lambda v: [cls.from_json(x) for x in v]


def _f(conv=None, key=None):
    """A result member: None when absent; ``conv`` turns its JSON into a value, ``key`` is its JSON name."""
    return field(default=None, metadata={"conv": conv, "key": key})


class _Result:
    @classmethod
    def from_json(cls, data):
        if data is None:
            return None
        kwargs = {}
        for f in fields(cls):
            if f.name == "raw":
                continue
            key = f.metadata.get("key") or f.name
            if key in data:
                v = data[key]
                conv = f.metadata.get("conv")
                kwargs[f.name] = conv(v) if conv is not None and v is not None else v
        return cls(**kwargs, raw=data)


@dataclass
class Training(_Result):
    """How far the verb's models include a write: ``change`` (0: it changes no model),
    ``trained_through``, ``pending``, and with ``wait=`` how the wait ended
    (``included``, ``timeout``, ``refused-busy``)."""

    change: Optional[int] = _f()
    trained_through: Optional[int] = _f()
    pending: Optional[bool] = _f()
    wait: Optional[str] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class LabelCounts(_Result):
    """A verb's demonstrations counted by label."""

    success: Optional[int] = _f()
    violation: Optional[int] = _f()
    neither: Optional[int] = _f()
    unlabelled: Optional[int] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class VerbTraining(_Result):
    """A verb's training state: its change counter (``changes``), the change its stored
    models include (``trained_through``), and ``pending`` (changes > trained_through)."""

    changes: Optional[int] = _f()
    trained_through: Optional[int] = _f()
    pending: Optional[bool] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class Verb(_Result):
    """A verb; ``models`` maps each stored model's kind (signature, vfsm-positive,
    vfsm-negative) to its version."""

    name: Optional[str] = _f()
    roles: Optional[List[str]] = _f()
    created_at: Optional[str] = _f()
    demonstrations: Optional[int] = _f()
    labels: Optional[LabelCounts] = _f(_one(LabelCounts))
    training: Optional[VerbTraining] = _f(_one(VerbTraining))
    models: Optional[Dict[str, int]] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class Demonstration(_Result):
    """A stored demonstration; ``trace`` only from get_demonstration, and with
    ``include="states"`` also ``states`` (the true propositions per step, consecutive
    identical states collapsed) and, for a tracks trace, ``step_frames`` (each step's
    first frame); ``training`` and ``models`` (kind → version, once not pending) from writes."""

    id: Optional[int] = _f()
    verb: Optional[str] = _f()
    source: Optional[str] = _f()
    label: Optional[str] = _f()
    labelled_by: Optional[str] = _f()
    binding: Optional[Dict[str, str]] = _f()
    trace_format: Optional[str] = _f()
    steps: Optional[int] = _f()
    fluents: Optional[int] = _f()
    scenario: Optional[str] = _f()
    created_at: Optional[str] = _f()
    updated_at: Optional[str] = _f()
    trace: Optional[Dict[str, Any]] = _f()
    states: Optional[List[List[str]]] = _f()
    step_frames: Optional[List[int]] = _f()
    training: Optional[Training] = _f(_one(Training))
    models: Optional[Dict[str, int]] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class Import(_Result):
    """The answer of import_lisp: the ids of the demonstrations made, one training change for all."""

    verb: Optional[str] = _f()
    imported: Optional[int] = _f()
    demonstrations: Optional[List[int]] = _f()
    training: Optional[Training] = _f(_one(Training))
    models: Optional[Dict[str, int]] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class ModelVersion(_Result):
    version: Optional[int] = _f()
    added: Optional[List[int]] = _f()
    removed: Optional[List[int]] = _f()
    count: Optional[int] = _f()
    trained_through: Optional[int] = _f()
    created_at: Optional[str] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class Model(_Result):
    """A verb's model: kind ``signature`` (``model`` is the signature JSON) or ``vfsm``
    (``positive`` and ``negative`` machines, dicts as the API gives them); ``etag``
    is the answer's ETag, for get_model(…, etag=) (an unchanged model: None)."""

    verb: Optional[str] = _f()
    kind: Optional[str] = _f()
    version: Optional[int] = _f()
    trained_on: Optional[List[int]] = _f()
    updated_at: Optional[str] = _f()
    model: Optional[Dict[str, Any]] = _f()
    trained_through: Optional[int] = _f()
    changes: Optional[int] = _f()
    pending: Optional[bool] = _f()
    positive: Optional[Dict[str, Any]] = _f()
    negative: Optional[Dict[str, Any]] = _f()
    excluded: Optional[List[Dict[str, Any]]] = _f()
    etag: Optional[str] = None
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class Ranked(_Result):
    verb: Optional[str] = _f()
    distance: Optional[float] = _f()
    votes: Optional[float] = _f()
    model_version: Optional[int] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class Classification(_Result):
    """``ranking``: best first."""

    method: Optional[str] = _f()
    sequence_length: Optional[int] = _f()
    ranking: Optional[List[Ranked]] = _f(_many(Ranked))
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class Occurrence(_Result):
    """An occurrence, violation (``step``) or rejected occurrence (``contact``)."""

    verb: Optional[str] = _f()
    binding: Optional[Dict[str, str]] = _f()
    start: Optional[int] = _f()
    end: Optional[int] = _f()
    step: Optional[int] = _f()
    contact: Optional[str] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class Recognition(_Result):
    occurrences: Optional[List[Occurrence]] = _f(_many(Occurrence))
    violations: Optional[List[Occurrence]] = _f(_many(Occurrence))
    rejected: Optional[List[Occurrence]] = _f(_many(Occurrence))
    bindings_searched: Optional[int] = _f()
    steps: Optional[int] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class Stream(_Result):
    id: Optional[str] = _f()
    verbs: Optional[List[str]] = _f()
    binding: Optional[Dict[str, str]] = _f()
    steps: Optional[int] = _f()
    recognizers: Optional[int] = _f()
    idle_timeout_seconds: Optional[float] = _f()
    states_url: Optional[str] = _f()
    events_url: Optional[str] = _f()
    last_event_id: Optional[int] = _f()
    event_connections: Optional[int] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class StreamEvent(_Result):
    """A live-recognition event: ``event`` is started, progress, accepted, rejected or violated."""

    id: Optional[int] = _f()
    event: Optional[str] = _f()
    verb: Optional[str] = _f()
    binding: Optional[Dict[str, str]] = _f()
    step: Optional[int] = _f()
    start: Optional[int] = _f()
    stage: Optional[int] = _f()
    stages: Optional[int] = _f()
    distance: Optional[int] = _f()
    contact: Optional[str] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class StatesResult(_Result):
    """The answer of post_states: the stream's counts and the events these states caused."""

    id: Optional[str] = _f()
    steps: Optional[int] = _f()
    recognizers: Optional[int] = _f()
    events: Optional[List[StreamEvent]] = _f(_many(StreamEvent))
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class ScenarioSet(_Result):
    """``scenarios``: how many (create, list), or the scenarios as JSON (get_scenarios)."""

    id: Optional[int] = _f()
    name: Optional[str] = _f()
    count: Optional[int] = _f()
    scenarios: Any = _f()
    created_at: Optional[str] = _f()
    url: Optional[str] = _f()
    verbs: Optional[List[Optional[str]]] = _f()
    warnings: Optional[List[str]] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class Execution(_Result):
    """An execution job (or teaching episode: ``episode`` true, ``demonstration`` the robot's
    trace once stored). ``status``: queued, running, succeeded, failed, cancelled, interrupted."""

    id: Optional[int] = _f()
    verb: Optional[str] = _f()
    scenario: Optional[int] = _f()
    index: Optional[int] = _f()
    binding: Optional[Dict[str, str]] = _f()
    planner: Optional[str] = _f()
    iterations: Optional[int] = _f()
    seed: Optional[int] = _f()
    threads: Optional[int] = _f()
    status: Optional[str] = _f()
    attempts: Optional[int] = _f()
    max_actions: Optional[int] = _f()
    progress: Optional[Dict[str, Any]] = _f()
    label: Optional[str] = _f()
    decided_step: Optional[int] = _f()
    accepted: Optional[bool] = _f()
    violated: Optional[bool] = _f()
    planning_seconds: Optional[float] = _f()
    simulations: Optional[int] = _f()
    trajectory: Optional[Dict[str, Any]] = _f()
    model_version: Optional[int] = _f()
    error: Optional[str] = _f()
    created_at: Optional[str] = _f()
    started_at: Optional[str] = _f()
    finished_at: Optional[str] = _f()
    events_url: Optional[str] = _f()
    cancel_requested: Optional[bool] = _f()
    episode: Optional[bool] = _f()
    demonstration: Optional[int] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)

    FINISHED = ("succeeded", "failed", "cancelled", "interrupted")

    @property
    def finished(self):
        return self.status in self.FINISHED


@dataclass
class Episode(_Result):
    """A teaching episode as listed: ``label`` the validator's label of the robot's run,
    ``demonstration`` {id, label, url, deleted} (the label the teacher gave it)."""

    id: Optional[int] = _f()
    execution_url: Optional[str] = _f()
    scenario: Optional[int] = _f()
    index: Optional[int] = _f()
    scenario_ref: Optional[str] = _f()
    status: Optional[str] = _f()
    label: Optional[str] = _f()
    actions: Optional[int] = _f()
    max_actions: Optional[int] = _f()
    planning_seconds: Optional[float] = _f()
    model_version: Optional[int] = _f()
    planner: Optional[str] = _f()
    demonstration: Optional[Dict[str, Any]] = _f()
    created_at: Optional[str] = _f()
    finished_at: Optional[str] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class Health(_Result):
    """/livez or /readyz: ``ok`` (status 200), ``status`` (``ready``, ``degraded``, …) and, while
    writes fail, ``writes`` (why)."""

    ok: bool = False
    status: Optional[str] = _f()
    writes: Optional[str] = _f()
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class Page(Generic[T]):
    """One page of a list: ``items`` and ``next_page_token`` (None on the last page)."""

    items: List[T]
    next_page_token: Optional[str] = None
    raw: Dict[str, Any] = field(default_factory=dict, repr=False)

    def __iter__(self):
        return iter(self.items)

    def __len__(self):
        return len(self.items)
