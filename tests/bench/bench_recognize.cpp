// Recognition speed:
//   BM_StreamingStates   states per second through a StreamingRecognizer on a
//                        20-node machine (3 chains of 7 stages: the start,
//                        18 inner nodes, the merged terminal)
//   BM_OfflineAllVerbs   one 1 000-step trace against 6 verbs' machines
#include <benchmark/benchmark.h>

#include "core/qual/random.h"
#include "core/recognize/recognizer.h"

namespace verbd {
namespace {

struct Setup {
  SymbolTable symbols;
  std::vector<PropId> props;
  Setup() {
    for (int i = 0; i < 24; ++i) props.push_back(symbols.intern("R" + std::to_string(i) + "(agent,place)"));
  }
  // Three chains of 7 random two-proposition stages, distinct first
  // stages: start + 3·6 inner nodes + the merged terminal = 20 nodes.
  Vfsm machine(std::uint64_t seed) const {
    Rng rng(seed);
    std::vector<Pmts> paths;
    for (int c = 0; c < 3; ++c) {
      Pmts p{State({props[static_cast<std::size_t>(2 * c)], props[static_cast<std::size_t>(2 * c + 1)]})};
      for (int k = 0; k < 6; ++k) {
        p.push_back(State({props[rng.below(props.size())], props[rng.below(props.size())]}));
      }
      paths.push_back(p);
    }
    return Vfsm::from_paths(paths);
  }
  Pmts trace(std::size_t n, std::uint64_t seed) const {
    Rng rng(seed);
    Pmts t;
    for (std::size_t i = 0; i < n; ++i) {
      std::vector<PropId> s;
      for (PropId p : props) {
        if (rng.below(4) == 0) s.push_back(p);
      }
      t.emplace_back(std::move(s));
    }
    return t;
  }
};

void BM_StreamingStates(benchmark::State& state) {
  const Setup s;
  const Vfsm pos = s.machine(1), neg = s.machine(2);
  const Pmts trace = s.trace(4096, 3);
  StreamingRecognizer r(&pos, &neg);
  std::vector<RecognitionEvent> events;
  std::size_t i = 0;
  for (auto _ : state) {
    events.clear();
    r.push(trace[i++ & 4095], events);
    benchmark::DoNotOptimize(events.data());
  }
  state.counters["nodes"] = static_cast<double>(pos.node_count());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_StreamingStates);

void BM_OfflineAllVerbs(benchmark::State& state) {
  const Setup s;
  std::vector<Vfsm> machines;
  for (std::uint64_t v = 0; v < 12; ++v) machines.push_back(s.machine(10 + v));
  const Pmts trace = s.trace(1000, 4);
  for (auto _ : state) {
    std::size_t found = 0;
    for (std::size_t v = 0; v < 6; ++v) {
      found += recognize(trace, machines[2 * v], &machines[2 * v + 1]).occurrences.size();
    }
    benchmark::DoNotOptimize(found);
  }
}
BENCHMARK(BM_OfflineAllVerbs)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace verbd

BENCHMARK_MAIN();
