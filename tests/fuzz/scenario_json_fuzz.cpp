// Fuzz harness: the JSON scenario codec (core/sim/scenario.h
// scenario_from_json), which reads POST /v1/scenarios JSON bodies and the
// scenarios of execution requests. The input is parsed by nlohmann::json, as
// the API and the store do; an array is read as the list of a scenario set.
// A scenario that parses is written back and read again, and takes one
// action in a world (scenario_world.h).
#include <cstddef>
#include <cstdint>

#include <nlohmann/json.hpp>

#include "core/sim/scenario.h"
#include "tests/fuzz/scenario_world.h"

namespace {

void one(const nlohmann::json& j) {
  auto s = verbd::sim::scenario_from_json(j);
  if (!s) return;
  verbd::fuzz::run_one_action(*s);
  (void)verbd::sim::scenario_from_json(verbd::sim::scenario_to_json(*s));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parsed = nlohmann::json::parse(data, data + size, nullptr, false);
  if (parsed.is_discarded()) return 0;
  if (parsed.is_array()) {
    for (const auto& j : parsed) one(j);
  } else {
    one(parsed);
  }
  return 0;
}
