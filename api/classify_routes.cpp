// POST /v1/classify: ranks the verbs for a trace (api/classifier.h).
#include <httplib.h>

#include <limits>

#include "api/api.h"
#include "api/input.h"
#include "api/limits.h"
#include "core/learn/training.h"
#include "core/qual/relational_trace.h"
#include "storage/codecs.h"

namespace verbd::api {

using namespace input;
using nlohmann::json;

Reply Api::classify(const Call& c) {
  if (!is_json_type(media_type(c.req))) {
    return Reply::fail({415, "unsupported-media-type", "send the query as application/json", "Content-Type"});
  }
  auto p = parse_json(c.body);
  if (p.problem) return Reply::fail(*p.problem);
  const json& j = p.value;
  if (auto e = expect_object(j, "")) return Reply::fail(*e);
  if (auto e = only_members(j, {"trace", "verbs", "method", "binding", "k"}, "")) return Reply::fail(*e);
  std::optional<std::string> method;
  if (auto e = opt_string(j, "method", &method)) return Reply::fail(*e);
  if (method && *method != "signature" && *method != "knn") {
    return Reply::fail(Problem::invalid("method must be signature or knn", "method"));
  }
  std::int32_t k = KnnOptions{}.k;
  if (j.contains("k")) {
    if (!j["k"].is_number_integer() || j["k"].get<std::int64_t>() < 1 || j["k"].get<std::int64_t>() > 1000) {
      return Reply::fail(Problem::invalid("k must be an integer in [1, 1000]", "k"));
    }
    k = j["k"].get<std::int32_t>();
  }
  std::vector<std::string> verbs;
  RoleBinding binding;
  // No bound on `verbs`: a classification ranks every verb asked for.
  if (auto e = verbs_and_binding(j, &verbs, &binding, std::numeric_limits<std::size_t>::max())) return Reply::fail(*e);
  if (!j.contains("trace")) return Reply::fail(Problem::invalid("missing member", "trace"));
  auto t = codecs_.decode(j["trace"], "trace");
  if (!t.ok()) return Reply::fail(t.problem);
  const auto query = lift(t.value->relational, binding);
  auto out = classifier_.classify(query, verbs, method.value_or("signature"), k,
                                  options_.work_limits.max_alignment_work);
  if (!out) return Reply::fail(problem_from(out.error()));
  if (out->over_limit) {
    return Reply::fail(too_much_work("the match values the " + out->method +
                                         " ranking would compute (query tokens equal to the models' tokens)",
                                     out->work, options_.work_limits.max_alignment_work, "max-alignment-work",
                                     "trace"));
  }
  json ranking = json::array();
  for (const auto& r : out->ranking) {
    json e{{"verb", r.verb}, {"distance", r.distance}};
    if (r.votes) e["votes"] = *r.votes;
    if (r.model_version > 0) e["model_version"] = r.model_version;
    ranking.push_back(std::move(e));
  }
  return Reply::json(200, {{"method", out->method}, {"sequence_length", out->sequence_length},
                           {"ranking", std::move(ranking)}});
}

}  // namespace verbd::api
