// POST /v1/recognize: offline recognition of one trace (api/offline_recognition.h
// says what is answered, including the contact rule's "rejected").
#include <algorithm>
#include <limits>

#include <httplib.h>

#include "api/api.h"
#include "api/input.h"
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
  std::size_t per_step = 0;
  for (const VerbMachines* vm : target->verbs) {
    per_step = std::max(per_step, StreamingRecognizer::step_work(*vm->program));
  }
  std::size_t per_pair = 0;
  if (__builtin_mul_overflow(steps, per_step, &per_pair) || __builtin_add_overflow(per_pair, cells, &per_pair)) {
    per_pair = std::numeric_limits<std::size_t>::max();
  }
  const WorkLimits& limits = options_.work_limits;
  if (*pairs > 0 && per_pair > limits.max_recognition_work / *pairs) {
    std::size_t total = 0;
    if (__builtin_mul_overflow(*pairs, per_pair, &total)) total = std::numeric_limits<std::size_t>::max();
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
