// The routes an operator and a load balancer use, open without a key:
// GET /livez, /readyz (503 while draining or when the store is not
// reachable; 200 "degraded" while writes fail), /metrics (Prometheus text) and /v1/openapi.json.
#include <httplib.h>

#include <cstdio>

#include "api/api.h"
#include "api/input.h"

namespace verbd::api {

using namespace input;
using nlohmann::json;

Reply Api::livez(const Call&) { return Reply::json(200, {{"status", "alive"}}); }

Reply Api::readyz(const Call&) {
  if (draining()) return Reply::fail({503, "draining", "the server is shutting down", ""});
  auto ping = store_.ping();
  if (!ping) return Reply::fail({503, "store-unavailable", "the store is not reachable: " + ping.error().message, ""});
  // Writes failing (a full disk, an I/O error) while reads still work: the
  // server stays in rotation for reads, and says why writes fail.
  if (auto fault = store_.write_fault()) return Reply::json(200, {{"status", "degraded"}, {"writes", fault->message}});
  return Reply::json(200, {{"status", "ready"}});
}

Reply Api::metrics_text(const Call&) {
  std::string out;
  metrics_.render(out);
  auto gauge = [&out](const char* name, const char* help, double v) {
    out += std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " gauge\n" + name + " ";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    out += buf;
    out += "\n";
  };
  if (auto s = store_.stats()) {
    gauge("verbd_verbs", "Verbs stored.", static_cast<double>(s->verbs));
    gauge("verbd_demonstrations", "Demonstrations stored.", static_cast<double>(s->demonstrations));
    gauge("verbd_models", "Learned models stored.", static_cast<double>(s->models));
    gauge("verbd_schema_version", "Schema version of the database (its backend's own sequence: SQLite file or PostgreSQL).", s->schema_version);
    gauge("verbd_scenario_sets", "Scenario sets stored.", static_cast<double>(s->scenario_sets));
    out += "# HELP verbd_executions Execution jobs stored, by status.\n# TYPE verbd_executions gauge\n";
    for (const auto& [status, n] : s->executions) {
      out += "verbd_executions{status=\"" + std::string(storage::job_status_name(status)) + "\"} " + std::to_string(n) + "\n";
    }
  }
  gauge("verbd_execution_queue_length", "Execution jobs waiting for a worker.", static_cast<double>(executions_.queued()));
  gauge("verbd_execution_queue_capacity", "Execution jobs that may wait (--execution-queue).",
        static_cast<double>(executions_.options().queue_capacity));
  gauge("verbd_execution_workers", "Simulator worker threads (--workers).", executions_.options().workers);
  gauge("verbd_executions_running", "Execution jobs running now.", executions_.running());
  gauge("verbd_kept_execution_logs", "Finished executions whose event logs are kept (--kept-execution-logs).",
        static_cast<double>(executions_.kept_logs()));
  gauge("verbd_kept_execution_log_bytes", "Bytes of the kept event logs (--kept-execution-log-bytes).",
        static_cast<double>(executions_.kept_log_bytes()));
  gauge("verbd_training_queue_length", "Verbs with changes the trainer has not built yet.",
        static_cast<double>(trainer_.queue_length()));
  gauge("verbd_training_waiting_requests", "Requests waiting (?wait=) for the trainer now.",
        static_cast<double>(training_waiters_.load()));
  const jobs::TrainerStats training = trainer_.stats();
  out += "# HELP verbd_training_builds_total Model builds of the trainer, by result.\n"
         "# TYPE verbd_training_builds_total counter\n";
  out += "verbd_training_builds_total{result=\"ok\"} " + std::to_string(training.builds_ok) + "\n";
  out += "verbd_training_builds_total{result=\"failed\"} " + std::to_string(training.builds_failed) + "\n";
  out += "# HELP verbd_training_claims_refused_total Builds left to another process that held the verb's training "
         "claim (several processes on one database).\n"
         "# TYPE verbd_training_claims_refused_total counter\n";
  out += "verbd_training_claims_refused_total " + std::to_string(training.claims_refused) + "\n";
  out += "# HELP verbd_training_build_seconds Time the trainer spent training one model, by kind.\n"
         "# TYPE verbd_training_build_seconds histogram\n";
  for (ModelKind kind : kModelKinds) {  // every kind, trained or not: the series exist from the start
    auto it = training.seconds.find(kind);
    const jobs::TrainerStats::Histogram h = it == training.seconds.end() ? jobs::TrainerStats::Histogram{} : it->second;
    append_histogram(out, "verbd_training_build_seconds", std::string("kind=\"") + model_kind_name(kind) + "\"",
                     jobs::TrainerStats::kBuckets, h.buckets, h.count, h.sum);
  }
  gauge("verbd_trainer_memory_bytes", "Estimated bytes the trainer keeps between builds (--max-trainer-memory-mb).",
        static_cast<double>(training.memory_bytes));
  out += "# HELP verbd_trainer_evictions_total Verb states the trainer dropped to stay within its memory budget.\n"
         "# TYPE verbd_trainer_evictions_total counter\n"
         "verbd_trainer_evictions_total " + std::to_string(training.evictions) + "\n";
  gauge("verbd_ready", "1 when the server accepts traffic, 0 while draining.", draining() ? 0 : 1);
  gauge("verbd_store_generation", "Committed changes to demonstrations or models since start.",
        static_cast<double>(store_.generation()));
  gauge("verbd_store_write_failing", "1 while writes fail (disk full, I/O error; see /readyz), 0 after a commit.",
        store_.write_fault() ? 1 : 0);
  gauge("verbd_resident_memory_bytes", "Resident set size of the process.", static_cast<double>(resident_bytes()));
  Reply r;
  r.body = std::move(out);
  r.content_type = "text/plain; version=0.0.4";
  return r;
}

Reply Api::openapi_doc(const Call&) { return Reply::json(200, openapi_); }

}  // namespace verbd::api
