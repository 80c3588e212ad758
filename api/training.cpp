// Read-your-writes of training (issue #16): the ?wait= parameter of the
// writes (uploads, imports, labels, deletes), the "training" and "models"
// members of their answers, and the verb's training state that GET
// …/model and …/model/events report. Writes never train: the trainer
// (server/jobs/trainer.h) builds off the request path, and a request that
// asks to wait blocks in Trainer::wait until its change is included or the
// wait ends; a wait that ends first still answers success (the write is
// committed), with "pending": true.
#include <httplib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "api/api.h"
#include "api/input.h"
#include "api/views.h"

namespace verbd::api {

using namespace input;
using nlohmann::json;

std::optional<Problem> Api::parse_wait(const httplib::Request& req, std::optional<std::chrono::milliseconds>* wait) const {
  wait->reset();
  if (!req.has_param("wait")) return std::nullopt;
  const std::string text = req.get_param_value("wait");
  const auto bad = Problem::bad_request("wait must be a duration: 10s, 500ms or a number of seconds", "wait");
  std::string number = text;
  double scale = 1000.0;  // to milliseconds
  if (number.size() > 2 && number.ends_with("ms")) {
    number.resize(number.size() - 2);
    scale = 1.0;
  } else if (number.size() > 1 && number.ends_with("s")) {
    number.resize(number.size() - 1);
  }
  if (number.empty() || number.find_first_not_of("0123456789.") != std::string::npos ||
      std::count(number.begin(), number.end(), '.') > 1 || number == ".") {
    return bad;
  }
  const double ms = std::stod(number) * scale;
  if (!std::isfinite(ms)) return bad;
  const auto bound = options_.max_training_wait;
  if (ms > static_cast<double>(bound.count())) {
    char limit[32];
    std::snprintf(limit, sizeof limit, "%g", static_cast<double>(bound.count()) / 1000.0);
    return Problem::bad_request("wait may be at most " + std::string(limit) +
                                    " s on this server (--max-training-wait-seconds)",
                                "wait");
  }
  *wait = std::chrono::milliseconds(static_cast<std::int64_t>(std::ceil(ms)));
  return std::nullopt;
}

Result<Api::TrainingNow> Api::training_now(const storage::Verb& v) {
  TrainingNow now;
  now.verb_id = v.id;
  now.changes = v.changes;
  // The trainer is the only writer of trained_through: what it stored last
  // is at least as new as the verb read before.
  if (auto trained = trainer_.trained(v.id); trained && trained->trained_through >= v.trained_through) {
    now.trained_through = trained->trained_through;
    now.versions = trained->versions;
    return now;
  }
  // Not built by this process yet: the store's.
  now.trained_through = v.trained_through;
  auto versions = store_.model_versions(v.id);
  if (!versions) return versions.error();
  now.versions = std::move(versions).value();
  return now;
}

json Api::verb_view(const storage::Verb& v) {
  json out = verb_json(v);
  auto now = training_now(v);
  if (!now) return out;  // the store is busy: the verb without its training
  // Pending: changes the stored models do not include yet (as in the model
  // answers, models_routes.cpp).
  out["training"] = {{"changes", now->changes},
                     {"trained_through", now->trained_through},
                     {"pending", now->changes > now->trained_through}};
  json models = json::object();
  for (const auto& [kind, version] : now->versions) models[model_kind_name(kind)] = version;
  out["models"] = std::move(models);
  return out;
}

void Api::add_training(json& out, const std::string& verb, std::int64_t change,
                       std::optional<std::chrono::milliseconds> wait) {
  // One read of the verb (its counters) per write's answer.
  auto v = store_.find_verb(verb);
  if (!v) return;
  std::optional<std::string> waited;
  if (wait) {
    if (v->trained_through >= change) {
      waited = "included";
    } else if (training_waiters_.fetch_add(1) >= options_.max_training_waiters) {
      waited = "refused-busy";  // answered at once: too many requests wait already
      training_waiters_.fetch_sub(1);
    } else {
      const bool reached = trainer_.wait(v->id, change, std::chrono::steady_clock::now() + *wait);
      training_waiters_.fetch_sub(1);
      waited = reached ? "included" : "timeout";
      // The wait may end on the store's counter before this process's
      // trainer published its build (trained() still empty): read the verb
      // again, or the answer would show the counters from before the wait.
      if (reached) {
        if (auto again = store_.find_verb(verb)) v = std::move(again);
      }
    }
  }
  auto now = training_now(*v);
  if (!now) return;
  const bool pending = now->trained_through < change;
  json training{{"change", change}, {"trained_through", now->trained_through}, {"pending", pending}};
  if (waited) training["wait"] = *waited;
  out["training"] = std::move(training);
  if (pending) return;
  json models = json::object();
  for (const auto& [kind, version] : now->versions) models[model_kind_name(kind)] = version;
  out["models"] = std::move(models);
}

}  // namespace verbd::api
