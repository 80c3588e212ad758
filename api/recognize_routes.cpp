// POST /v1/recognize: offline recognition of one trace (api/offline_recognition.h
// says what is answered, including the contact rule's "rejected").
#include <algorithm>

#include <httplib.h>

#include "api/api.h"
#include "api/input.h"
#include "api/limits.h"
#include "api/offline_recognition.h"

namespace verbd::api {

using nlohmann::json;
using namespace input;

Reply Api::recognize(const Call& c) {
  json j;
  if (auto e = json_body(c, &j)) return Reply::fail(*e);
  if (auto e = only_members(j, {"trace", "verbs", "binding"}, "")) return Reply::fail(*e);
  std::vector<std::string> verbs;
  RoleBinding binding;
  if (auto e = verbs_and_binding(j, &verbs, &binding)) return Reply::fail(*e);
  if (!j.contains("trace")) return Reply::fail(Problem::invalid("missing member", "trace"));
  auto t = codecs_.decode(j["trace"], "trace");
  if (!t.ok()) return Reply::fail(t.problem);
  auto snap = recognizers_.snapshot();
  if (!snap) return Reply::fail(problem_from(snap.error()));
  auto target = recognizers_.target(**snap, verbs, binding);
  if (!target) return Reply::fail(problem_from(target.error()));
  // Each (verb, binding) pair runs over the whole trace, every step costing
  // its cells and the largest searched verb's step work (encoding a state
  // over its alphabet, testing the start's edges): bound the product.
  auto pairs = recognition_pairs(*target, t.value->relational);
  if (!pairs) return Reply::fail(problem_from(pairs.error()));
  const std::size_t cells = trace_cells(t.value->relational);
  const auto steps = static_cast<std::size_t>(std::max<std::int32_t>(t.value->relational.length, 0));
  const std::size_t per_step = step_work(*target);
  const std::size_t total = saturating_mul(*pairs, saturating_add(cells, saturating_mul(steps, per_step)));
  const WorkLimits& limits = options_.work_limits;
  if (total > limits.max_recognition_work) {
    return Reply::fail(too_much_work("the recognition work, " + std::to_string(*pairs) +
                                         " (verb, binding) pairs x (" + std::to_string(cells) + " trace cells + " +
                                         std::to_string(steps) + " steps x " + std::to_string(per_step) +
                                         " per step),",
                                     total, limits.max_recognition_work, "max-recognition-work", "trace"));
  }
  auto out = recognize_trace(**snap, *target, t.value->relational);
  if (!out) return Reply::fail(problem_from(out.error()));
  (*out)["steps"] = t.value->relational.length;
  return Reply::json(200, *out);
}

}  // namespace verbd::api
