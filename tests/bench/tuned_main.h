// The main() of the benchmarks whose numbers depend on the process tuning
// (server/process_tuning.h): they measure the process as the verbd
// executable runs it, tuned at start-up; VERBD_UNTUNED=1 measures without.
#pragma once

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "server/process_tuning.h"

namespace verbd::bench {

inline int tuned_main(int argc, char** argv) {
  const char* untuned = std::getenv("VERBD_UNTUNED");
  if (untuned == nullptr || std::string(untuned) != "1") verbd::tune_process();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

}  // namespace verbd::bench
