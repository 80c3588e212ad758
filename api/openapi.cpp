// The OpenAPI 3 document served at /v1/openapi.json. tests/api checks that
// every route Api registers is documented here and nothing else is.
#include <nlohmann/json.hpp>

#include "api/api.h"

namespace verbd::api {

namespace {

const char* const kDocument = R"json(
{
  "openapi": "3.0.3",
  "info": {
    "title": "verbd",
    "version": "0.1.0",
    "description": "Learns verb meanings from labelled demonstrations and classifies episodes. Errors are RFC 9457 application/problem+json documents whose `field` names the offending input. Every response carries X-Request-ID (given by the client or generated). POSTs that create (all but streams) accept Idempotency-Key. Request bodies are bounded (default 16 MiB, counted after decompression); every route estimates the work its input asks for and answers 422 too-much-work past a limit, naming the limit and its flag; Range headers are ignored; every 429 and 503 carries Retry-After. When the server runs with --api-keys, /v1 routes need `Authorization: Bearer <key>`; GET needs a read or write key, other methods a write key."
  },
  "servers": [{"url": "http://127.0.0.1:8080"}],
  "components": {
    "securitySchemes": {"bearer": {"type": "http", "scheme": "bearer"}},
    "parameters": {
      "verb": {"name": "verb", "in": "path", "required": true, "schema": {"type": "string", "pattern": "^[A-Za-z][A-Za-z0-9._-]{0,63}$"}},
      "id": {"name": "id", "in": "path", "required": true, "schema": {"type": "integer", "minimum": 1}},
      "wait": {"name": "wait", "in": "query", "required": false, "description": "Block until the verb's models include this write (read-your-writes), at most this long: a duration `10s`, `500ms` or a number of seconds, bounded by --max-training-wait-seconds (default 30; past it 400). A wait that ends first still answers success with training.pending true (the write is committed); when --max-training-waiters requests wait already, the answer comes at once with training.wait refused-busy.", "schema": {"type": "string", "example": "10s"}},
      "idempotency": {"name": "Idempotency-Key", "in": "header", "required": false, "description": "Replays the first response of a create with the same key and body; 422 when reused with another body. A key is remembered for --idempotency-ttl-seconds (default 24 h); reused after that it is a new request.", "schema": {"type": "string", "maxLength": 200}}
    },
    "responses": {
      "Problem": {"description": "An error", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "RequestTimeout": {"description": "request-timeout: the request line, headers and body did not arrive within --request-timeout-seconds; the connection is closed", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "RequestLineTooLong": {"description": "request-line-too-long: the request line is longer than 8192 bytes; the connection is closed", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "BadFraming": {"description": "Refused by the transport before routing, the connection closed: body-not-allowed (a body or Transfer-Encoding on a method that takes none), invalid-content-length (not a number, or sent twice), conflicting-framing (Content-Length with Transfer-Encoding)", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "HeadersTooLarge": {"description": "headers-too-large or too-many-headers: past --max-header-bytes or --max-header-count; the connection is closed", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "BodyTooLarge": {"description": "The body is larger than --max-body-bytes, or (memory-budget) it alone would need more than --memory-budget", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
      "Unavailable": {"description": "too-many-connections (past --http-threads + --max-event-connections), memory-budget (the requests in flight hold --memory-budget), storage-full, or another temporary refusal; Retry-After says when to try again", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}}
    },
    "schemas": {
      "Problem": {"type": "object", "required": ["type", "title", "status", "detail"], "properties": {
        "type": {"type": "string", "example": "urn:verbd:problem:invalid-field"},
        "title": {"type": "string"}, "status": {"type": "integer"}, "detail": {"type": "string"},
        "instance": {"type": "string"}, "field": {"type": "string", "example": "trace.fluents[3].end"},
        "request_id": {"type": "string"}}},
      "NewVerb": {"type": "object", "required": ["name"], "additionalProperties": false, "properties": {
        "name": {"type": "string"}, "roles": {"type": "array", "maxItems": 16, "items": {"type": "string"}}}},
      "Verb": {"type": "object", "properties": {
        "name": {"type": "string"}, "roles": {"type": "array", "items": {"type": "string"}},
        "created_at": {"type": "string", "format": "date-time"}, "demonstrations": {"type": "integer"},
        "labels": {"type": "object", "description": "the demonstrations counted by label", "properties": {
          "success": {"type": "integer"}, "violation": {"type": "integer"}, "neither": {"type": "integer"}, "unlabelled": {"type": "integer"}}},
        "training": {"type": "object", "description": "the verb's change counter, the change its stored models include, and whether changes wait for a build (changes > trained_through); left out, with models, when the store is too busy to read them", "properties": {
          "changes": {"type": "integer"}, "trained_through": {"type": "integer"}, "pending": {"type": "boolean"}}},
        "models": {"type": "object", "description": "the version of each stored model by kind (signature, vfsm-positive, vfsm-negative)", "additionalProperties": {"type": "integer"}}}},
      "Training": {"type": "object", "description": "Writes answer before their models are built (the trainer builds off the request path). A model includes this write once the verb's trained_through >= change.", "required": ["change", "trained_through", "pending"], "properties": {
        "change": {"type": "integer", "description": "the verb's change counter of this write (0: it changes no model: unlabelled, neither)"},
        "trained_through": {"type": "integer", "description": "the change counter the verb's stored models include"},
        "pending": {"type": "boolean", "description": "trained_through < change: the models do not include this write yet"},
        "wait": {"type": "string", "enum": ["included", "timeout", "refused-busy"], "description": "with ?wait= only: how the wait ended"}}},
      "TrainedVersions": {"type": "object", "description": "when not pending: the versions of the verb's models that include this write (only the kinds that exist)", "properties": {
        "signature": {"type": "integer"}, "vfsm-positive": {"type": "integer"}, "vfsm-negative": {"type": "integer"}}},
      "Binding": {"type": "object", "description": "role → object name; objects distinct", "additionalProperties": {"type": "string"}},
      "Trace": {"type": "object", "description": "Exactly one of `states`, `fluents` or `tracks` (raw object states per frame, turned into the WW2D relational states). Consecutive identical states are collapsed.", "properties": {
        "states": {"type": "array", "minItems": 1, "items": {"type": "array", "items": {"type": "string", "maxLength": 1024}}},
        "fluents": {"type": "array", "items": {"type": "object", "required": ["p", "start", "end"], "properties": {
          "p": {"type": "string", "maxLength": 1024}, "start": {"type": "integer", "minimum": 0}, "end": {"type": "integer", "minimum": 0}}}},
        "length": {"type": "integer", "minimum": 1, "description": "fluents only; default: the largest end"},
        "tracks": {"type": "object", "required": ["objects", "frames"], "additionalProperties": false, "properties": {
          "objects": {"type": "array", "minItems": 1, "maxItems": 64, "items": {"type": "object", "required": ["name", "className"], "additionalProperties": false, "properties": {
            "name": {"type": "string", "description": "no '(', ')' or ','"}, "className": {"type": "string", "enum": ["agent", "obstacle"]},
            "radius": {"type": "number", "exclusiveMinimum": 0, "description": "metres; default 0.25 (agent), 0.5 (obstacle)"}}}},
          "frames": {"type": "array", "minItems": 1, "maxItems": 100000, "description": "one per step; each one state per object, in object order; at most 10 000 000 (ordered object pair, frame) combinations", "items": {"type": "array", "items": {"type": "object", "required": ["x", "y"], "additionalProperties": false, "properties": {
            "x": {"type": "number"}, "y": {"type": "number"}, "heading": {"type": "number", "description": "radians, 0 along +x, default 0"},
            "vx": {"type": "number"}, "vy": {"type": "number"}, "omega": {"type": "number"}}}}}}}}},
      "NewDemonstration": {"type": "object", "required": ["trace"], "additionalProperties": false, "properties": {
        "source": {"type": "string", "enum": ["teacher", "robot"], "default": "teacher"},
        "label": {"type": "string", "enum": ["success", "violation", "neither"], "nullable": true},
        "binding": {"$ref": "#/components/schemas/Binding"},
        "scenario": {"type": "string", "maxLength": 256},
        "trace": {"$ref": "#/components/schemas/Trace"}}},
      "Demonstration": {"type": "object", "properties": {
        "id": {"type": "integer"}, "verb": {"type": "string"},
        "source": {"type": "string", "enum": ["teacher", "robot"]},
        "label": {"type": "string", "enum": ["success", "violation", "neither"], "nullable": true},
        "binding": {"$ref": "#/components/schemas/Binding"},
        "trace_format": {"type": "string", "enum": ["states", "fluents", "tracks"]},
        "steps": {"type": "integer"}, "fluents": {"type": "integer"},
        "scenario": {"type": "string", "nullable": true},
        "created_at": {"type": "string", "format": "date-time"}, "updated_at": {"type": "string", "format": "date-time"},
        "trace": {"$ref": "#/components/schemas/Trace"},
        "states": {"type": "array", "items": {"type": "array", "items": {"type": "string"}}, "description": "with ?include=states: the true propositions per collapsed step"},
        "step_frames": {"type": "array", "items": {"type": "integer"}, "description": "with ?include=states, a tracks trace: the first frame of each step"},
        "training": {"$ref": "#/components/schemas/Training"}, "models": {"$ref": "#/components/schemas/TrainedVersions"}}},
      "VfsmPart": {"type": "object", "properties": {
        "version": {"type": "integer"}, "trained_on": {"type": "array", "items": {"type": "integer"}},
        "updated_at": {"type": "string"}, "learner": {"type": "string", "enum": ["sig"]}, "fraction": {"type": "number"},
        "fraction_used": {"type": "number"}, "note": {"type": "string"}, "traces": {"type": "integer"},
        "machine": {"type": "object", "description": "verbd.vfsm/1: nodes, terminal, edges [{from, to, label}] (lifted: role names)"}}},
      "RecognizeRequest": {"type": "object", "required": ["trace"], "additionalProperties": false, "properties": {
        "trace": {"$ref": "#/components/schemas/Trace"},
        "verbs": {"type": "array", "items": {"type": "string"}, "description": "default: every verb with a Verb FSM"},
        "binding": {"$ref": "#/components/schemas/Binding"}}},
      "Occurrence": {"type": "object", "properties": {
        "verb": {"type": "string"}, "binding": {"$ref": "#/components/schemas/Binding"},
        "start": {"type": "integer"}, "end": {"type": "integer"}, "step": {"type": "integer", "description": "violations: the step the negative machine accepted"},
        "contact": {"type": "string", "description": "rejected: the trace's contact no training demonstration held"}}},
      "Recognition": {"type": "object", "properties": {
        "occurrences": {"type": "array", "items": {"$ref": "#/components/schemas/Occurrence"}},
        "violations": {"type": "array", "items": {"$ref": "#/components/schemas/Occurrence"}},
        "rejected": {"type": "array", "description": "occurrences not reported because the trace holds a contact between two of the verb's roles that no success demonstration held (and not at every step)",
                     "items": {"type": "object", "properties": {
                       "verb": {"type": "string"}, "binding": {"$ref": "#/components/schemas/Binding"},
                       "start": {"type": "integer"}, "end": {"type": "integer"}, "contact": {"type": "string"}}}},
        "bindings_searched": {"type": "integer"}, "steps": {"type": "integer"}}},
      "NewStream": {"type": "object", "additionalProperties": false, "properties": {
        "verbs": {"type": "array", "items": {"type": "string"}},
        "binding": {"$ref": "#/components/schemas/Binding"}}},
      "Stream": {"type": "object", "properties": {
        "id": {"type": "string"}, "verbs": {"type": "array", "items": {"type": "string"}}, "binding": {"$ref": "#/components/schemas/Binding"},
        "steps": {"type": "integer"}, "recognizers": {"type": "integer"}, "idle_timeout_seconds": {"type": "number"},
        "states_url": {"type": "string"}, "events_url": {"type": "string"}, "last_event_id": {"type": "integer"}}},
      "StreamEvent": {"type": "object", "properties": {
        "id": {"type": "integer"}, "event": {"type": "string", "enum": ["started", "progress", "accepted", "rejected", "violated"], "description": "rejected: an acceptance that breaks the contact rule (the fields of accepted, plus contact)"},
        "verb": {"type": "string"}, "binding": {"$ref": "#/components/schemas/Binding"}, "step": {"type": "integer"},
        "start": {"type": "integer"}, "stage": {"type": "integer"}, "stages": {"type": "integer"}, "distance": {"type": "integer"},
        "contact": {"type": "string", "description": "rejected only: the contact no demonstration held"}}},
      "ClassifyRequest": {"type": "object", "required": ["trace"], "additionalProperties": false, "properties": {
        "trace": {"$ref": "#/components/schemas/Trace"},
        "verbs": {"type": "array", "items": {"type": "string"}, "description": "default: every verb with a model"},
        "method": {"type": "string", "enum": ["signature", "knn"], "default": "signature"},
        "binding": {"$ref": "#/components/schemas/Binding"},
        "k": {"type": "integer", "minimum": 1, "maximum": 1000, "default": 10}}},
      "Classification": {"type": "object", "properties": {
        "method": {"type": "string"}, "sequence_length": {"type": "integer"},
        "ranking": {"type": "array", "items": {"type": "object", "properties": {
          "verb": {"type": "string"}, "distance": {"type": "number"}, "votes": {"type": "number"}, "model_version": {"type": "integer"}}}}}},
      "Scenario": {"type": "object", "description": "SI units: metres, radians, m/s, rad/s. In YAML bodies the teacher files' format (x, y in 0.2 m, heading in π/4).", "required": ["objects"], "properties": {
        "verb": {"type": "string", "enum": ["go", "go_via", "follow", "intercept", "avoid", "meet"]}, "source": {"type": "string"},
        "objects": {"type": "array", "minItems": 1, "items": {"type": "object", "required": ["name", "className", "x", "y"], "properties": {
          "name": {"type": "string"}, "className": {"type": "string", "enum": ["agent", "obstacle"]},
          "x": {"type": "number", "description": "inside the 25 m room, radius included"}, "y": {"type": "number", "description": "inside the 25 m room, radius included"},
          "heading": {"type": "number", "minimum": -1000, "maximum": 1000}, "vx": {"type": "number", "minimum": -100, "maximum": 100}, "vy": {"type": "number", "minimum": -100, "maximum": 100},
          "omega": {"type": "number", "minimum": -100, "maximum": 100}, "radius": {"type": "number", "minimum": 0.05, "maximum": 5}}}},
        "actions": {"type": "array", "items": {"type": "string", "example": "person 1000"}}}},
      "ScenarioSet": {"type": "object", "properties": {
        "id": {"type": "integer"}, "name": {"type": "string"}, "count": {"type": "integer"},
        "scenarios": {"description": "POST and list: how many; GET /v1/scenarios/{id}: the scenarios", "oneOf": [{"type": "integer"}, {"type": "array", "items": {"$ref": "#/components/schemas/Scenario"}}]},
        "created_at": {"type": "string", "format": "date-time"}, "url": {"type": "string"},
        "verbs": {"type": "array", "items": {"type": "string", "nullable": true}}, "warnings": {"type": "array", "items": {"type": "string"}}}},
      "NewExecution": {"type": "object", "required": ["scenario"], "additionalProperties": false, "properties": {
        "scenario": {"type": "integer", "minimum": 1, "description": "the id of a scenario set"},
        "index": {"type": "integer", "minimum": 0, "default": 0},
        "binding": {"$ref": "#/components/schemas/Binding", "description": "role → object; roles left out are bound from the scenario's layout (agent = the controlled agent, place, waypoint, the other agent)"},
        "planner": {"type": "string", "enum": ["uct", "ml"], "default": "uct"},
        "iterations": {"type": "integer", "minimum": 1, "maximum": 10000000, "default": 500, "description": "uct: simulations per decision"},
        "seed": {"type": "integer", "minimum": 0, "default": 1},
        "max_actions": {"type": "integer", "minimum": 1, "maximum": 1000, "description": "The horizon in actions; without it, the scene's: twice the scripted teacher's actions on this scene when the verb has a teacher that succeeds there, else twice (the way / 0.375 m + the actions of a half turn); at least 30, at most 1000 (README, Execution horizon)"},
        "threads": {"type": "integer", "minimum": 1, "maximum": 64, "default": 1, "description": "uct: root-parallel threads; ml: look-ahead threads"}}},
      "Execution": {"type": "object", "properties": {
        "id": {"type": "integer"}, "verb": {"type": "string"}, "scenario": {"type": "integer"}, "index": {"type": "integer"},
        "binding": {"$ref": "#/components/schemas/Binding"}, "planner": {"type": "string", "enum": ["uct", "ml"]},
        "iterations": {"type": "integer"}, "seed": {"type": "integer"}, "threads": {"type": "integer"},
        "status": {"type": "string", "enum": ["queued", "running", "succeeded", "failed", "cancelled", "interrupted"]},
        "attempts": {"type": "integer", "description": "1 + the times the job was re-queued after a stop or crash, or claimed again after its worker's lease expired"},
        "max_actions": {"type": "integer", "nullable": true, "description": "the horizon the job runs with: the request's, else the scene's once the job has started (null while a job without max_actions is queued)"},
        "progress": {"type": "object", "properties": {"actions": {"type": "integer"}, "max_actions": {"type": "integer", "nullable": true}}},
        "label": {"type": "string", "enum": ["success", "violation", "neither"], "nullable": true, "description": "the validator's; null until done and for verbs WW2D has no validator for"},
        "decided_step": {"type": "integer", "nullable": true}, "accepted": {"type": "boolean", "nullable": true}, "violated": {"type": "boolean", "nullable": true},
        "planning_seconds": {"type": "number", "nullable": true}, "simulations": {"type": "integer", "nullable": true},
        "trajectory": {"type": "object", "description": "when done (succeeded or cancelled): objects [{name, className, radius}] and steps [{step, action, objects [{name, x, y, heading, vx, vy, omega}], state [propositions]}]"},
        "model_version": {"type": "integer", "nullable": true}, "error": {"type": "string", "nullable": true},
        "created_at": {"type": "string"}, "started_at": {"type": "string", "nullable": true}, "finished_at": {"type": "string", "nullable": true},
        "events_url": {"type": "string"}, "cancel_requested": {"type": "boolean"},
        "worker": {"type": "string", "nullable": true, "description": "while running: the worker that holds the job (host:pid:n)"},
        "episode": {"type": "boolean", "description": "a teaching episode (POST /v1/verbs/{verb}/episodes)"},
        "demonstration": {"type": "integer", "nullable": true, "description": "episodes: the robot's trace, stored as an unlabelled robot demonstration when the job succeeded"}}},
      "Episode": {"type": "object", "properties": {
        "id": {"type": "integer", "description": "the execution job's id"}, "execution_url": {"type": "string"},
        "scenario": {"type": "integer"}, "index": {"type": "integer"},
        "scenario_ref": {"type": "string", "description": "scenarios/{set}#{index}: the robot demonstration's scenario; give the teacher's demonstration the same"},
        "status": {"type": "string", "enum": ["queued", "running", "succeeded", "failed", "cancelled", "interrupted"]},
        "label": {"type": "string", "enum": ["success", "violation", "neither"], "nullable": true, "description": "the validator's label of the robot's run"},
        "actions": {"type": "integer"}, "max_actions": {"type": "integer", "nullable": true, "description": "the horizon, as the Execution's"},
        "planning_seconds": {"type": "number", "nullable": true},
        "model_version": {"type": "integer", "nullable": true, "description": "0: the episode ran on an empty model"},
        "planner": {"type": "string"},
        "demonstration": {"type": "object", "nullable": true, "properties": {
          "id": {"type": "integer"}, "label": {"type": "string", "enum": ["success", "violation", "neither"], "nullable": true, "description": "the teacher's (or the validator's, with auto=true); null until labelled"},
          "url": {"type": "string"}, "deleted": {"type": "boolean"}}},
        "created_at": {"type": "string"}, "finished_at": {"type": "string", "nullable": true}}}
    }
  },
  "security": [{"bearer": []}],
  "paths": {
    "/v1/verbs": {
      "post": {"operationId": "createVerb", "summary": "Create a verb with ordered roles",
        "parameters": [{"$ref": "#/components/parameters/idempotency"}],
        "requestBody": {"required": true, "content": {"application/json": {"schema": {"$ref": "#/components/schemas/NewVerb"}}}},
        "responses": {"201": {"description": "Created", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Verb"}}}},
          "409": {"$ref": "#/components/responses/Problem"}, "422": {"$ref": "#/components/responses/Problem"}}},
      "get": {"operationId": "listVerbs", "summary": "List verbs, a page at a time, in creation order",
        "parameters": [{"name": "page_size", "in": "query", "schema": {"type": "integer", "minimum": 1, "maximum": 500, "default": 50}},
          {"name": "page_token", "in": "query", "schema": {"type": "string"}, "description": "next_page_token of the previous page"}],
        "responses": {"200": {"description": "A page of verbs", "content": {"application/json": {"schema": {"type": "object", "properties": {"verbs": {"type": "array", "items": {"$ref": "#/components/schemas/Verb"}},
          "next_page_token": {"type": "string", "nullable": true}}}}}},
          "422": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/verbs/{verb}": {
      "parameters": [{"$ref": "#/components/parameters/verb"}],
      "get": {"operationId": "getVerb", "summary": "One verb",
        "responses": {"200": {"description": "The verb", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Verb"}}}}, "404": {"$ref": "#/components/responses/Problem"}}},
      "delete": {"operationId": "deleteVerb", "summary": "Delete a verb with its demonstrations and models",
        "responses": {"204": {"description": "Deleted"}, "404": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/verbs/{verb}/model/versions": {
      "parameters": [{"$ref": "#/components/parameters/verb"},
        {"name": "kind", "in": "query", "schema": {"type": "string", "enum": ["signature", "vfsm-positive", "vfsm-negative"], "default": "signature"}}],
      "get": {"operationId": "listModelVersions", "summary": "The model's history, a page at a time, oldest first: every version with the demonstrations added and removed since the version before, how many it was trained on, and the verb's change counter its build read (0 for versions made before schema 6)",
        "parameters": [{"name": "page_size", "in": "query", "schema": {"type": "integer", "minimum": 1, "maximum": 500, "default": 50}},
          {"name": "page_token", "in": "query", "schema": {"type": "string"}, "description": "next_page_token of the previous page"}],
        "responses": {"200": {"description": "A page of versions", "content": {"application/json": {"schema": {"type": "object", "properties": {
          "verb": {"type": "string"}, "kind": {"type": "string"}, "versions": {"type": "array", "items": {"type": "object", "properties": {
            "version": {"type": "integer"}, "added": {"type": "array", "items": {"type": "integer"}}, "removed": {"type": "array", "items": {"type": "integer"}},
            "count": {"type": "integer"}, "trained_through": {"type": "integer"}, "created_at": {"type": "string"}}}},
          "next_page_token": {"type": "string", "nullable": true}}}}}},
          "404": {"$ref": "#/components/responses/Problem"}, "422": {"$ref": "#/components/responses/Problem"}}}},
    "/v1/verbs/{verb}/model": {
      "parameters": [{"$ref": "#/components/parameters/verb"},
        {"name": "kind", "in": "query", "schema": {"type": "string", "enum": ["signature", "vfsm"], "default": "signature"}},
        {"name": "format", "in": "query", "description": "vfsm only: json, dot (Graphviz text) or svg (rendered by Graphviz `dot`, 5 s timeout)", "schema": {"type": "string", "enum": ["json", "dot", "svg"], "default": "json"}}],
      "get": {"operationId": "getModel", "summary": "The verb's learned model with its version and training set",
        "description": "kind=signature: `model` is the signature JSON (verbd.signature/1). kind=vfsm: the Verb FSMs, `positive` (from success demonstrations, signature-pruned learner, fraction 0.8) and `negative` (from violations; empty when none), each with its own version and training set; the top-level `version` increases whenever either changes. The JSON answers carry `trained_through` (the verb's change counter the models include), `changes` (the verb's counter now) and `pending` (changes > trained_through: changes wait for a build), and a strong ETag: If-None-Match with it answers 304 without a body.",
        "parameters": [{"name": "If-None-Match", "in": "header", "required": false, "schema": {"type": "string"}, "description": "the ETag of an earlier answer: 304 while the answer is the same"}],
        "responses": {"304": {"description": "Not modified (JSON formats): the answer's ETag is the one given"},
          "200": {"description": "The model (JSON formats: with an ETag header)", "content": {
          "application/json": {"schema": {"type": "object", "properties": {
            "verb": {"type": "string"}, "kind": {"type": "string"}, "version": {"type": "integer"},
            "trained_on": {"type": "array", "items": {"type": "integer"}}, "updated_at": {"type": "string"}, "model": {"type": "object"},
            "trained_through": {"type": "integer"}, "changes": {"type": "integer"}, "pending": {"type": "boolean"},
            "positive": {"$ref": "#/components/schemas/VfsmPart"}, "negative": {"$ref": "#/components/schemas/VfsmPart"},
            "excluded": {"type": "array", "description": "Labelled demonstrations stored before today's work limits and over them (--max-trace-cells, --max-allen-pairs): they train none of the verb's models", "items": {"type": "object", "properties": {"demonstration": {"type": "integer"}, "why": {"type": "string"}}}}}}},
          "text/vnd.graphviz": {"schema": {"type": "string"}},
          "image/svg+xml": {"schema": {"type": "string"}}}},
          "404": {"$ref": "#/components/responses/Problem"}, "422": {"$ref": "#/components/responses/Problem"},
          "503": {"description": "format=svg: Graphviz is not installed or timed out (Retry-After)", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}}}}
    },
    "/v1/verbs/{verb}/model/events": {
      "parameters": [{"$ref": "#/components/parameters/verb"},
        {"name": "Last-Event-ID", "in": "header", "required": false, "description": "Resume: events only once trained_through is above this", "schema": {"type": "integer"}}],
      "get": {"operationId": "modelEvents", "summary": "Server-Sent Events `model-ready` {verb, trained_through, changes, pending, versions {kind: version}}: one at once with the current state, then one each time the verb's stored models advance (event id: trained_through); a keep-alive comment every ~10 s; the stream ends when the verb is deleted or the server stops",
        "responses": {"200": {"description": "An event stream", "content": {"text/event-stream": {"schema": {"type": "string"}}}},
          "400": {"$ref": "#/components/responses/Problem"}, "404": {"$ref": "#/components/responses/Problem"},
          "429": {"description": "This client holds its share of the event connections, --max-event-connections-per-client (Retry-After)", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
          "503": {"description": "Too many open event connections, --max-event-connections (Retry-After)", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}}}}
    },
    "/v1/verbs/{verb}/demonstrations": {
      "parameters": [{"$ref": "#/components/parameters/verb"}],
      "post": {"operationId": "createDemonstration", "summary": "Upload a demonstration; it is committed and answered at once, and a success or violation label trains the verb's models off the request path (see `training`; ?wait= to block until they include it)",
        "parameters": [{"$ref": "#/components/parameters/idempotency"}, {"$ref": "#/components/parameters/wait"}],
        "requestBody": {"required": true, "content": {
          "application/json": {"schema": {"$ref": "#/components/schemas/NewDemonstration"}},
          "application/x-ndjson": {"schema": {"type": "string"}, "description": "Line 1: {source, label, binding, scenario, format: states|fluents|tracks, length?, objects? (tracks)}; each further line one state (array of propositions), one fluent {p, start, end} or one frame (array of object states {x, y, …})."}}},
        "responses": {"201": {"description": "Stored", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Demonstration"}}}},
          "400": {"$ref": "#/components/responses/Problem"}, "404": {"$ref": "#/components/responses/Problem"},
          "413": {"$ref": "#/components/responses/Problem"}, "422": {"$ref": "#/components/responses/Problem"}}},
      "get": {"operationId": "listDemonstrations", "summary": "The verb's demonstrations in id order, without traces",
        "parameters": [{"name": "page_size", "in": "query", "schema": {"type": "integer", "minimum": 1, "maximum": 500, "default": 50}},
          {"name": "page_token", "in": "query", "schema": {"type": "string"}, "description": "next_page_token of the previous page"},
          {"name": "label", "in": "query", "schema": {"type": "string", "enum": ["success", "violation", "neither", "unlabelled"]}, "description": "only those with this label (unlabelled: none)"},
          {"name": "source", "in": "query", "schema": {"type": "string", "enum": ["teacher", "robot"]}, "description": "only those from this source"}],
        "responses": {"200": {"description": "A page", "content": {"application/json": {"schema": {"type": "object", "properties": {
          "demonstrations": {"type": "array", "items": {"$ref": "#/components/schemas/Demonstration"}},
          "next_page_token": {"type": "string", "nullable": true}}}}}},
          "404": {"$ref": "#/components/responses/Problem"}, "422": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/verbs/{verb}:import": {
      "parameters": [{"$ref": "#/components/parameters/verb"}, {"$ref": "#/components/parameters/idempotency"},
        {"name": "label", "in": "query", "schema": {"type": "string", "enum": ["success", "violation", "neither"], "default": "success"}},
        {"name": "source", "in": "query", "schema": {"type": "string", "enum": ["teacher", "robot"], "default": "teacher"}},
        {"name": "binding", "in": "query", "schema": {"type": "string", "example": "agent:wubble"}, "description": "role:object pairs separated by commas"},
        {"$ref": "#/components/parameters/wait"}],
      "post": {"operationId": "importLisp", "summary": "Import a Kerr Lisp fluent file: every episode becomes a labelled teacher demonstration, in one transaction (one training change for all of them)",
        "requestBody": {"required": true, "content": {"text/plain": {"schema": {"type": "string"}}}},
        "responses": {"201": {"description": "Imported", "content": {"application/json": {"schema": {"type": "object", "properties": {
          "verb": {"type": "string"}, "imported": {"type": "integer"}, "demonstrations": {"type": "array", "items": {"type": "integer"}},
          "training": {"$ref": "#/components/schemas/Training"}, "models": {"$ref": "#/components/schemas/TrainedVersions"}}}}}},
          "404": {"$ref": "#/components/responses/Problem"}, "413": {"$ref": "#/components/responses/Problem"}, "422": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/demonstrations/{id}": {
      "parameters": [{"$ref": "#/components/parameters/id"}],
      "get": {"operationId": "getDemonstration", "summary": "One demonstration with its trace as uploaded",
        "parameters": [{"name": "include", "in": "query", "required": false, "schema": {"type": "string", "enum": ["states"]},
          "description": "states: also `states`, the relational form's true propositions per step (consecutive identical states collapsed, whatever the trace's format: the steps POST /v1/recognize counts), and for a tracks trace `step_frames`, the first frame of each step. 422 too-much-work when the states would pass --max-body-bytes (estimated before collapsing); 503 memory-budget while the requests in flight hold the memory building them needs"}],
        "responses": {"200": {"description": "The demonstration", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Demonstration"}}}}, "404": {"$ref": "#/components/responses/Problem"}, "422": {"$ref": "#/components/responses/Problem"}}},
      "delete": {"operationId": "deleteDemonstration", "summary": "Delete a demonstration; the models are retrained without it off the request path",
        "parameters": [{"$ref": "#/components/parameters/wait"}],
        "responses": {"204": {"description": "Deleted. The training state as headers (a 204 has no body): Training-Change, Training-Trained-Through, Training-Pending (true|false) and, with ?wait=, Training-Wait (included|timeout|refused-busy)"}, "404": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/demonstrations/{id}/label": {
      "parameters": [{"$ref": "#/components/parameters/id"}],
      "put": {"operationId": "setLabel", "summary": "Relabel a demonstration, or let the verb's validator label it (auto=true); the models are retrained off the request path (see `training`; ?wait= to block until they include it)",
        "parameters": [{"$ref": "#/components/parameters/wait"}, {"name": "auto", "in": "query", "schema": {"type": "boolean", "default": false}, "description": "true: the server's WW2D validator of the verb labels the stored trace under its binding (send no body); 422 no-validator for other verbs"}],
        "requestBody": {"required": false, "content": {"application/json": {"schema": {"type": "object", "required": ["label"], "properties": {
          "label": {"type": "string", "enum": ["success", "violation", "neither"], "nullable": true}}}}}},
        "responses": {"200": {"description": "The relabelled demonstration (labelled_by: validator with auto=true)", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Demonstration"}}}},
          "404": {"$ref": "#/components/responses/Problem"}, "422": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/classify": {
      "post": {"operationId": "classify", "summary": "Rank verbs for a whole episode, best first",
        "requestBody": {"required": true, "content": {"application/json": {"schema": {"$ref": "#/components/schemas/ClassifyRequest"}}}},
        "responses": {"200": {"description": "The ranking", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Classification"}}}},
          "404": {"$ref": "#/components/responses/Problem"}, "409": {"$ref": "#/components/responses/Problem"}, "422": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/recognize": {
      "post": {"operationId": "recognize", "summary": "If and when verbs happened in a trace, and which objects did them",
        "description": "Without a (full) binding, the trace's objects are searched over the verbs' unbound roles (at most 5000 verb-binding pairs; past it 422 naming `binding`).",
        "requestBody": {"required": true, "content": {"application/json": {"schema": {"$ref": "#/components/schemas/RecognizeRequest"}}}},
        "responses": {"200": {"description": "Occurrences and violations", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Recognition"}}}},
          "404": {"$ref": "#/components/responses/Problem"}, "409": {"$ref": "#/components/responses/Problem"}, "422": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/streams": {
      "post": {"operationId": "createStream", "summary": "Open a live-recognition stream (in memory: streams do not survive a restart; idle streams expire)",
        "requestBody": {"required": true, "content": {"application/json": {"schema": {"$ref": "#/components/schemas/NewStream"}}}},
        "responses": {"201": {"description": "The stream", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Stream"}}}},
          "404": {"$ref": "#/components/responses/Problem"}, "409": {"$ref": "#/components/responses/Problem"}, "422": {"$ref": "#/components/responses/Problem"},
          "429": {"description": "This client (API key, or remote address without keys) holds its share of the open streams, --max-streams-per-client (Retry-After)", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
          "503": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/streams/{id}": {
      "parameters": [{"name": "id", "in": "path", "required": true, "schema": {"type": "string"}}],
      "get": {"operationId": "getStream", "summary": "A stream's state",
        "responses": {"200": {"description": "The stream", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Stream"}}}},
          "404": {"$ref": "#/components/responses/Problem"}}},
      "delete": {"operationId": "closeStream", "summary": "Close a stream; its event connections end",
        "responses": {"204": {"description": "Closed"}, "404": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/streams/{id}/states": {
      "parameters": [{"name": "id", "in": "path", "required": true, "schema": {"type": "string"}}],
      "post": {"operationId": "postStates", "summary": "Feed the next states (same format as a trace's states); returns the events they caused",
        "requestBody": {"required": true, "content": {"application/json": {"schema": {"type": "object", "additionalProperties": false, "properties": {
          "states": {"type": "array", "minItems": 1, "items": {"type": "array", "items": {"type": "string"}}},
          "state": {"type": "array", "items": {"type": "string"}}}}}}},
        "responses": {"200": {"description": "The events", "content": {"application/json": {"schema": {"type": "object", "properties": {
          "id": {"type": "string"}, "steps": {"type": "integer"}, "recognizers": {"type": "integer"},
          "events": {"type": "array", "items": {"$ref": "#/components/schemas/StreamEvent"}}}}}}},
          "404": {"description": "Unknown, closed or expired stream", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
          "422": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/streams/{id}/events": {
      "parameters": [{"name": "id", "in": "path", "required": true, "schema": {"type": "string"}},
        {"name": "Last-Event-ID", "in": "header", "required": false, "description": "Resume after this event id", "schema": {"type": "integer"}}],
      "get": {"operationId": "streamEvents", "summary": "The stream's events as Server-Sent Events (`id:`, `event:`, `data:` a StreamEvent JSON); ends when the stream closes",
        "responses": {"200": {"description": "An event stream", "content": {"text/event-stream": {"schema": {"type": "string"}}}},
          "400": {"$ref": "#/components/responses/Problem"}, "404": {"$ref": "#/components/responses/Problem"},
          "429": {"description": "This client (API key, or remote address without keys) holds its share of the event connections, --max-event-connections-per-client (Retry-After)", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
          "503": {"description": "Too many open event connections (Retry-After)", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}}}}
    },
    "/v1/scenarios": {
      "post": {"operationId": "createScenarios", "summary": "Store a list of scenarios (YAML as in the teacher files, or JSON)",
        "parameters": [{"$ref": "#/components/parameters/idempotency"}, {"name": "name", "in": "query", "description": "YAML bodies: the set's name", "schema": {"type": "string"}},
          {"name": "verb", "in": "query", "description": "YAML bodies: the verb of documents without a `verb` key", "schema": {"type": "string"}}],
        "requestBody": {"required": true, "content": {
          "application/yaml": {"schema": {"type": "string"}, "description": "`---`-separated documents with `start` and `actions` (also text/yaml)"},
          "application/json": {"schema": {"oneOf": [{"type": "object", "required": ["scenarios"], "properties": {"name": {"type": "string"}, "scenarios": {"type": "array", "items": {"$ref": "#/components/schemas/Scenario"}}}}, {"$ref": "#/components/schemas/Scenario"}]}}}},
        "responses": {"201": {"description": "Stored (Location: /v1/scenarios/{id})", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/ScenarioSet"}}}},
          "400": {"$ref": "#/components/responses/Problem"}, "413": {"$ref": "#/components/responses/Problem"},
          "415": {"$ref": "#/components/responses/Problem"}, "422": {"$ref": "#/components/responses/Problem"}}},
      "get": {"operationId": "listScenarios", "summary": "The scenario sets in id order, without their scenarios",
        "parameters": [{"name": "page_size", "in": "query", "schema": {"type": "integer", "minimum": 1, "maximum": 500, "default": 50}},
          {"name": "page_token", "in": "query", "schema": {"type": "string"}}],
        "responses": {"200": {"description": "A page", "content": {"application/json": {"schema": {"type": "object", "properties": {
          "scenario_sets": {"type": "array", "items": {"$ref": "#/components/schemas/ScenarioSet"}}, "next_page_token": {"type": "string", "nullable": true}}}}}},
          "422": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/scenarios/{id}": {
      "parameters": [{"$ref": "#/components/parameters/id"}],
      "get": {"operationId": "getScenarios", "summary": "A scenario set with its scenarios (JSON, SI units)",
        "responses": {"200": {"description": "The set", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/ScenarioSet"}}}}, "404": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/verbs/{verb}/executions": {
      "parameters": [{"$ref": "#/components/parameters/verb"}],
      "post": {"operationId": "createExecution", "summary": "Queue an execution job: the robot plans the verb on a stored scenario",
        "parameters": [{"$ref": "#/components/parameters/idempotency"}],
        "description": "uct: UCT over the verb's stored Verb FSMs. ml: the maximum-likelihood baseline, fitted at job start on the verb's success demonstrations. A job plans with models that include every demonstration labelled before it was submitted: when training is pending it first waits for the trainer (a progress event with waiting: waiting-for-model). Jobs run on the server's worker threads (--workers) behind a bounded queue (--execution-queue); they are stored, and a job a stop or crash interrupted runs again at the next start.",
        "requestBody": {"required": true, "content": {"application/json": {"schema": {"$ref": "#/components/schemas/NewExecution"}}}},
        "responses": {"202": {"description": "Queued (Location: /v1/executions/{id})", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Execution"}}}},
          "404": {"description": "Unknown verb or scenario set", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
          "409": {"description": "The verb has no Verb FSM yet (no success demonstration) and no training pending", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
          "422": {"$ref": "#/components/responses/Problem"},
          "429": {"description": "The execution queue is full (Retry-After)", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
          "503": {"description": "The server is shutting down (Retry-After)", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}}}}
    },
    "/v1/verbs/{verb}/episodes": {
      "parameters": [{"$ref": "#/components/parameters/verb"}],
      "post": {"operationId": "createEpisode", "summary": "A teaching episode: the robot performs the verb with its current model (an execution job, also on an empty model); when it finishes its trace becomes a robot demonstration waiting for a label",
        "parameters": [{"$ref": "#/components/parameters/idempotency"}],
        "description": "Same body and answers as POST /v1/verbs/{verb}/executions, except that a verb without a Verb FSM is executed with an empty one. Then label the robot's demonstration (PUT /v1/demonstrations/{id}/label, or ?auto=true) and post the teacher's demonstration of the same scenario.",
        "requestBody": {"required": true, "content": {"application/json": {"schema": {"$ref": "#/components/schemas/NewExecution"}}}},
        "responses": {"202": {"description": "Queued (Location: /v1/executions/{id})", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Execution"}}}},
          "404": {"description": "Unknown verb or scenario set", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
          "422": {"$ref": "#/components/responses/Problem"},
          "429": {"description": "The execution queue is full (Retry-After)", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
          "503": {"description": "The server is shutting down (Retry-After)", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}}}},
      "get": {"operationId": "listEpisodes", "summary": "The verb's teaching episodes in order, with the validator's label of each robot run and the label its demonstration was given: a learning curve",
        "parameters": [{"name": "page_size", "in": "query", "schema": {"type": "integer", "minimum": 1, "maximum": 500, "default": 50}},
          {"name": "page_token", "in": "query", "schema": {"type": "string"}}],
        "responses": {"200": {"description": "A page", "content": {"application/json": {"schema": {"type": "object", "properties": {
          "verb": {"type": "string"}, "episodes": {"type": "array", "items": {"$ref": "#/components/schemas/Episode"}}, "next_page_token": {"type": "string", "nullable": true}}}}}},
          "404": {"$ref": "#/components/responses/Problem"}, "422": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/executions": {
      "get": {"operationId": "listExecutions", "summary": "Execution jobs in id order, without trajectories",
        "parameters": [{"name": "verb", "in": "query", "schema": {"type": "string"}},
          {"name": "status", "in": "query", "schema": {"type": "string", "enum": ["queued", "running", "succeeded", "failed", "cancelled", "interrupted"]}},
          {"name": "page_size", "in": "query", "schema": {"type": "integer", "minimum": 1, "maximum": 500, "default": 50}},
          {"name": "page_token", "in": "query", "schema": {"type": "string"}}],
        "responses": {"200": {"description": "A page", "content": {"application/json": {"schema": {"type": "object", "properties": {
          "executions": {"type": "array", "items": {"$ref": "#/components/schemas/Execution"}}, "next_page_token": {"type": "string", "nullable": true}}}}}},
          "404": {"$ref": "#/components/responses/Problem"}, "422": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/executions/{id}": {
      "parameters": [{"$ref": "#/components/parameters/id"}],
      "get": {"operationId": "getExecution", "summary": "An execution job: status, progress and, when done, label and trajectory",
        "responses": {"200": {"description": "The job", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Execution"}}}}, "404": {"$ref": "#/components/responses/Problem"}}}
    },
    "/v1/executions/{id}/events": {
      "parameters": [{"$ref": "#/components/parameters/id"},
        {"name": "Last-Event-ID", "in": "header", "required": false, "description": "Resume after this event id", "schema": {"type": "integer"}}],
      "get": {"operationId": "executionEvents", "summary": "The job's events as Server-Sent Events: queued, started, progress (after each action: actions, max_actions, action, objects (each object's name, x, y, heading after it), planning_seconds), then one final succeeded | failed | cancelled | interrupted event whose data is the Execution; the stream ends after it",
        "responses": {"200": {"description": "An event stream", "content": {"text/event-stream": {"schema": {"type": "string"}}}},
          "400": {"$ref": "#/components/responses/Problem"}, "404": {"$ref": "#/components/responses/Problem"},
          "410": {"description": "execution-log-evicted: the job finished and its log is no longer kept (--kept-execution-logs, --kept-execution-log-bytes); GET /v1/executions/{id} has its outcome", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
          "429": {"description": "This client (API key, or remote address without keys) holds its share of the event connections, --max-event-connections-per-client (Retry-After)", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}},
          "503": {"description": "Too many open event connections (Retry-After)", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}}}}
    },
    "/v1/executions/{id}:cancel": {
      "parameters": [{"$ref": "#/components/parameters/id"}],
      "post": {"operationId": "cancelExecution", "summary": "Cancel a job: a queued one at once, a running one within one planner decision",
        "responses": {"202": {"description": "Cancelled, or asked to stop (cancel_requested)", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Execution"}}}},
          "404": {"$ref": "#/components/responses/Problem"},
          "409": {"description": "The job has finished", "content": {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}}}}
    },
    "/v1/openapi.json": {
      "get": {"operationId": "openapi", "summary": "This document", "security": [], "responses": {"200": {"description": "OpenAPI 3", "content": {"application/json": {}}}}}
    },
    "/livez": {
      "get": {"operationId": "livez", "summary": "The process is alive", "security": [], "responses": {"200": {"description": "Alive", "content": {"application/json": {}}}}}
    },
    "/readyz": {
      "get": {"operationId": "readyz", "summary": "Ready for traffic: store reachable, migrations done, not draining", "security": [],
        "responses": {"200": {"description": "Ready: status ready, or degraded (with writes: why) while writes fail and reads are served", "content": {"application/json": {}}}, "503": {"$ref": "#/components/responses/Problem"}}}
    },
    "/metrics": {
      "get": {"operationId": "metrics", "summary": "Prometheus metrics: requests by route and status, latency histograms, stored counts, the trainer (verbd_training_queue_length, verbd_training_builds_total{result}, verbd_training_build_seconds{kind}, verbd_training_waiting_requests, verbd_trainer_memory_bytes, verbd_trainer_evictions_total)", "security": [],
        "responses": {"200": {"description": "Prometheus text format 0.0.4", "content": {"text/plain": {}}}}}
    }
  }
}
)json";

// The refusals any request may get before (or instead of) its route: the
// transport's framing checks, deadline and header caps, and the overload answers. Added to
// every operation here rather than written into each one.
void add_common_refusals(nlohmann::json& doc) {
  auto ref = [](const char* name) { return nlohmann::json{{"$ref", std::string("#/components/responses/") + name}}; };
  for (auto& [path, item] : doc["paths"].items()) {
    for (auto& [method, op] : item.items()) {
      if (method == "parameters") continue;
      auto& responses = op["responses"];
      if (!responses.contains("400")) responses["400"] = ref("BadFraming");
      if (!responses.contains("408")) responses["408"] = ref("RequestTimeout");
      if (!responses.contains("414")) responses["414"] = ref("RequestLineTooLong");
      if (!responses.contains("431")) responses["431"] = ref("HeadersTooLarge");
      if (!responses.contains("503")) responses["503"] = ref("Unavailable");
      const bool takes_body = method == "post" || method == "put" || method == "patch";
      if (takes_body && !responses.contains("413")) responses["413"] = ref("BodyTooLarge");
    }
  }
}

}  // namespace

nlohmann::json openapi_document() {
  auto doc = nlohmann::json::parse(kDocument);
  add_common_refusals(doc);
  return doc;
}

}  // namespace verbd::api
