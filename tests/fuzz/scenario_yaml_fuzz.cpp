// Fuzz harness: the teacher's YAML scenario reader (core/sim/scenario_yaml,
// yaml-cpp), which reads POST /v1/scenarios YAML bodies. A scenario that
// parses is written back and read again, so the writer meets odd values too,
// and each of its scenarios takes one action in a world (scenario_world.h).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/sim/scenario_yaml.h"
#include "tests/fuzz/scenario_world.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto scenarios = verbd::sim::parse_scenarios_yaml(text, "fuzz.yaml", "go");
  if (!scenarios) return 0;
  for (const auto& s : *scenarios) verbd::fuzz::run_one_action(s);
  const std::string again = verbd::sim::scenarios_to_yaml(*scenarios);
  (void)verbd::sim::parse_scenarios_yaml(again, "again.yaml", "go");
  return 0;
}
