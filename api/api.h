// Api: the REST surface of verbd, version /v1, on a cpp-httplib server.
//
// install() registers every route, and the handlers every request passes
// through: a pre-routing handler (request id, authentication, the memory
// budget reserved by Content-Length before any body byte is read; a body's
// framing was checked by the transport, server/request_stream.h, before
// this runs), an error handler that turns
// any bare error status into application/problem+json, an exception handler
// that never leaks exception text, and a logger that records metrics and one
// log line per request. POST and PUT bodies are read through a counting
// content reader, so the size bound holds for chunked and for compressed
// bodies (counted after decompression) alike.
//
// Files: api.cpp holds the route table and install() (the middleware); the
// handlers live in one file per resource (verbs_routes.cpp, …); input.h
// parses requests, views.h writes stored things, problem.h maps an Error to
// problem+json. The execution jobs run in server/jobs/.
//
// Ownership and threading: an Api borrows the Store (which must outlive it)
// and is shared by all server threads; its handlers are thread-safe. The
// route table is fixed by the constructor.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/auth.h"
#include "api/classifier.h"
#include "api/limits.h"
#include "api/memory_budget.h"
#include "api/metrics.h"
#include "api/recognition_models.h"
#include "api/refusal.h"
#include "api/streams.h"
#include "api/trace_codec.h"
#include "server/jobs/executions.h"
#include "server/jobs/trainer.h"
#include "storage/store.h"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace verbd::api {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3 };
// Receives structured log records ({"msg", "request_id", …}).
using LogSink = std::function<void(LogLevel, const nlohmann::json&)>;

struct ApiOptions {
  std::size_t max_body_bytes = std::size_t{16} << 20;  // after decompression
  ApiKeys keys;                                       // empty: no authentication
  LogSink log;                                        // may be empty
  LogLevel log_level = LogLevel::kInfo;               // records below are not even built
  TraceLimits trace_limits;
  StreamOptions streams;                              // live recognition
  jobs::ExecutionOptions executions;                  // execution jobs: workers, queue
  std::chrono::milliseconds graphviz_timeout{5000};   // dot -Tsvg
  WorkLimits work_limits;                             // work one request may cause (api/limits.h)
  // In-flight request memory, all requests together (api/memory_budget.h); 0: unbounded.
  std::size_t memory_budget_bytes = std::size_t{1} << 30;
  jobs::TrainerOptions training;                      // the trainer (server/jobs/trainer.h)
  // ?wait= on writes: the longest wait a request may ask for, and how many
  // requests may wait at once (past it they answer at once, pending).
  std::chrono::milliseconds max_training_wait{30000};
  std::size_t max_training_waiters = 64;
};

// A reply of a route handler: a JSON (or text) body, or a problem.
struct Reply {
  int status = 200;
  std::string body;
  std::string content_type = "application/json";
  std::vector<std::pair<std::string, std::string>> headers;
  std::optional<Problem> problem;
  // When set, writes the response itself (status, headers, a streaming
  // content provider) instead of `body`: used by Server-Sent Events.
  std::function<void(httplib::Response&)> raw;

  static Reply json(int status, const nlohmann::json& j);
  static Reply fail(Problem p);
};

// What a handler sees: the request, its body (already bounded) and id.
struct Call {
  const httplib::Request& req;
  const std::string& body;
  const std::string& request_id;
  const std::string& client;  // whom per-client quotas count: "key:…" (a key's hash prefix) or "addr:<ip>"
};

class Api {
 public:
  struct Route {
    std::string method;  // GET, POST, PUT, DELETE
    std::string path;    // OpenAPI template: /v1/verbs/{verb}
    bool needs_auth = true;
    std::function<Reply(const Call&)> handler;
  };

  Api(storage::Store& store, ApiOptions options);
  Api(const Api&) = delete;
  Api& operator=(const Api&) = delete;

  void install(httplib::Server& server);

  // Draining: /readyz answers 503 and responses ask clients to close.
  void set_draining(bool draining) { draining_.store(draining); }
  bool draining() const { return draining_.load(); }

  const std::vector<Route>& routes() const { return routes_; }
  const nlohmann::json& openapi() const { return openapi_; }
  Metrics& metrics() { return metrics_; }
  // The execution jobs: the server starts them after it listens and shuts
  // them down first on SIGTERM.
  jobs::Executions& executions() { return executions_; }
  // The trainer: the server starts it after the store opens, before it
  // serves, and shuts it down before the store closes.
  jobs::Trainer& trainer() { return trainer_; }
  // A request the transport answered itself, before routing: one log record
  // (warn) and verbd_http_refusals_total{reason}. Thread-safe.
  void record_refusal(const Refusal& r);

 private:
  void add(std::string method, std::string path, std::function<Reply(const Call&)> handler, bool needs_auth = true);
  void log(LogLevel level, nlohmann::json record) const;

  // Route handlers, one file per resource: verbs_routes.cpp,
  // models_routes.cpp, demonstrations_routes.cpp, classify_routes.cpp,
  // scenarios_routes.cpp, executions_routes.cpp, episodes_routes.cpp,
  // operations_routes.cpp; recognition and streams (still in api.cpp).
  Reply create_verb(const Call& c);
  Reply list_verbs(const Call& c);
  Reply get_verb(const Call& c);
  Reply delete_verb(const Call& c);
  Reply get_model(const Call& c);
  Reply list_model_versions(const Call& c);
  Reply model_events(const Call& c);  // GET /v1/verbs/{verb}/model/events (SSE)
  Reply vfsm_model(const Call& c, const std::string& verb);
  Reply create_demonstration(const Call& c);
  Reply import_lisp(const Call& c);
  Reply list_demonstrations(const Call& c);
  Reply get_demonstration(const Call& c);
  Reply delete_demonstration(const Call& c);
  Reply set_label(const Call& c);
  Reply auto_label(const Call& c, std::int64_t id, std::optional<std::chrono::milliseconds> wait);
  Reply classify(const Call& c);
  // Recognition (recognize_routes.cpp) and live streams (streams_routes.cpp).
  Reply recognize(const Call& c);
  Reply create_stream(const Call& c);
  Reply get_stream(const Call& c);
  Reply delete_stream(const Call& c);
  Reply post_states(const Call& c);
  Reply stream_events(const Call& c);
  Reply create_scenarios(const Call& c);
  Reply list_scenarios(const Call& c);
  Reply get_scenarios(const Call& c);
  Reply create_execution(const Call& c);
  Reply submit_job(const Call& c, bool episode);  // POST …/executions and …/episodes
  Reply list_executions(const Call& c);
  Reply get_execution(const Call& c);
  Reply execution_events(const Call& c);
  Reply cancel_execution(const Call& c);
  Reply create_episode(const Call& c);
  Reply list_episodes(const Call& c);
  // 503 + Retry-After when every event connection is taken; `instead` says
  // what the client can do meanwhile (streams_routes.cpp).
  Reply too_many_event_connections(const std::string& instead) const;
  // The answer to a refused event connection (nullopt when admitted): the
  // 503 above when all are taken, 429 + Retry-After when this client holds
  // its share of them.
  std::optional<Reply> event_connection_refused(Admission admission, const std::string& instead) const;
  Reply livez(const Call& c);
  Reply readyz(const Call& c);
  Reply metrics_text(const Call& c);
  Reply openapi_doc(const Call& c);

  // Idempotency (idempotency.cpp): the replay of an earlier create, if the
  // key was used; none without a key or for a new one.
  // `wait`: a demonstration's replay waits for its training as the first
  // request would have (training.cpp).
  std::optional<Reply> replay(const std::string& key, const std::string& fingerprint,
                              std::optional<std::chrono::milliseconds> wait = std::nullopt);
  std::optional<Reply> replay(const std::optional<storage::IdempotencyKey>& key,
                              std::optional<std::chrono::milliseconds> wait = std::nullopt);
  // The answer to a create the store refused: the replay of what a
  // concurrent request with the same key created (kReplay), else the problem.
  Reply refused_create(const Error& e, const std::optional<storage::IdempotencyKey>& key);

  // Read-your-writes (training.cpp). parse_wait reads ?wait= (a duration:
  // 10s, 500ms, or seconds) bounded by max_training_wait; none without it.
  std::optional<Problem> parse_wait(const httplib::Request& req, std::optional<std::chrono::milliseconds>* wait) const;
  // The training of verb `v` (as just read) as the API shows it: counters
  // and the versions of its models.
  struct TrainingNow {
    std::int64_t verb_id = 0;
    std::int64_t changes = 0;
    std::int64_t trained_through = 0;
    std::map<ModelKind, std::int64_t> versions;
  };
  Result<TrainingNow> training_now(const storage::Verb& v);
  // A verb as the verb routes answer it: verb_json() with "training"
  // {changes, trained_through, pending: changes > trained_through} and
  // "models" {kind: version} (from the trainer's last build, else one read
  // of the store).
  nlohmann::json verb_view(const storage::Verb& v);
  // Adds "training" {change, trained_through, pending[, wait]} to a write's
  // answer `out` (and "models" once the change is included), after waiting
  // up to `wait` for the trainer when asked. Nothing when the verb is gone.
  void add_training(nlohmann::json& out, const std::string& verb, std::int64_t change,
                    std::optional<std::chrono::milliseconds> wait);

  storage::Store& store_;
  ApiOptions options_;
  TraceCodecs codecs_;
  Classifier classifier_;
  RecognitionModels recognizers_;
  Streams streams_;
  jobs::Trainer trainer_;  // before executions_, whose jobs wait on it
  jobs::Executions executions_;
  std::atomic<std::size_t> training_waiters_{0};  // requests in Trainer::wait now
  Metrics metrics_;
  std::vector<Route> routes_;
  nlohmann::json openapi_;
  std::atomic<bool> draining_{false};
  MemoryBudget memory_{options_.memory_budget_bytes};
};

// The OpenAPI 3 document of every route (openapi.cpp).
nlohmann::json openapi_document();

}  // namespace verbd::api
