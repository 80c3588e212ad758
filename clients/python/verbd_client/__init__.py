"""verbd_client: the Python client of verbd's REST API (standard library only).

    from verbd_client import Client, traces
    c = Client("http://127.0.0.1:8080")
    c.create_verb("go", ["agent", "place"])
    c.upload_demonstration("go", traces.states([["InFrontOf(r2,home)"], ["Collision(r2,home)"]]),
                           label="success", binding={"agent": "r2", "place": "home"}, wait=10)
    print(c.classify(traces.states([["Collision(r2,home)"]])).ranking)
"""

from . import traces
from .client import OPERATIONS, Client
from .errors import ProblemError, TransportError, VerbdError
from .models import (Classification, Demonstration, Episode, Execution, Health, Import, LabelCounts, Model,
                     ModelVersion, Occurrence, Page, Ranked, Recognition, ScenarioSet, StatesResult, Stream,
                     StreamEvent, Training, Verb, VerbTraining)
from .sse import Event, EventStream

__all__ = [
    "Client", "OPERATIONS", "traces", "ProblemError", "TransportError", "VerbdError", "Event", "EventStream",
    "Classification", "Demonstration", "Episode", "Execution", "Health", "Import", "LabelCounts", "Model",
    "ModelVersion", "Occurrence", "Page", "Ranked", "Recognition", "ScenarioSet", "StatesResult", "Stream",
    "StreamEvent", "Training", "Verb", "VerbTraining",
]
__version__ = "0.1.0"
