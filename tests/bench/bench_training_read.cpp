// Benchmark of the trainer's cold-start read: one full Store::training_delta
// (every labelled demonstration of a verb, decoded, checked and lifted) over
// N generated WW2D-sized demonstrations (30-100 steps, ~30 fluents over 10
// propositions of (r2, home)), as the first build of a verb after a restart
// pays it. The store is filled once per N in a temporary folder (the trace as
// uploaded is stood in for by the fluents' JSON); counters: db_bytes is the
// file's size, demos/s the demonstrations read per second.
//   build/tests/bench/bench_training_read --benchmark_filter='BM_FullTrainingRead/10000$'
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <memory>
#include <random>

#include "storage/codecs.h"
#include "storage/sqlite_store.h"

namespace verbd::storage {
namespace {

// One demonstration: each proposition toggles on and off at random steps.
RelationalTrace ww2d_like(std::mt19937& rng) {
  static const char* const kProps[] = {
      "Collision(r2,home)", "Motion(r2,)",          "DistanceDecreasing(r2,home)", "DistanceIncreasing(r2,home)",
      "InFrontOf(r2,home)", "Behind(r2,home)",      "LeftOf(r2,home)",             "RightOf(r2,home)",
      "Rotating(r2,)",      "DistanceStable(r2,home)"};
  RelationalTrace t;
  t.length = std::uniform_int_distribution<std::int32_t>(30, 100)(rng);
  for (const char* p : kProps) {
    std::int32_t at = std::uniform_int_distribution<std::int32_t>(0, 10)(rng);
    for (int k = 0; k < 3 && at < t.length; ++k) {
      const std::int32_t end = std::min(t.length, at + std::uniform_int_distribution<std::int32_t>(1, 15)(rng));
      t.fluents.push_back({p, at, end});
      at = end + std::uniform_int_distribution<std::int32_t>(1, 15)(rng);
    }
  }
  return t;
}

struct Filled {
  std::filesystem::path dir;
  std::unique_ptr<SqliteStore> store;
  std::int64_t verb_id = 0;
  double db_bytes = 0;
};

std::map<std::int64_t, Filled> cache;  // by n; removed when the run ends

// The store holding `n` success demonstrations of verb go (filled once per n).
Filled& filled(std::int64_t n) {
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  Filled f;
  f.dir = std::filesystem::temp_directory_path() /
          ("verbd-bench-training-read-" + std::to_string(::getpid()) + "-" + std::to_string(n));
  std::filesystem::remove_all(f.dir);
  std::filesystem::create_directories(f.dir);
  const auto path = (f.dir / "b.db").string();
  f.store = std::move(SqliteStore::open({path}).value());
  f.verb_id = f.store->create_verb("go", {"agent", "place"}, std::nullopt).value().id;
  std::mt19937 rng(16);
  constexpr std::int64_t kBatch = 1000;
  for (std::int64_t done = 0; done < n; done += kBatch) {
    std::vector<NewDemonstration> batch;
    for (std::int64_t i = done; i < std::min(n, done + kBatch); ++i) {
      NewDemonstration d;
      d.label = Label::kSuccess;
      d.binding = {{"agent", "r2"}, {"place", "home"}};
      d.trace_format = "fluents";
      d.relational = ww2d_like(rng);
      d.trace_json = relational_to_json(d.relational);
      batch.push_back(std::move(d));
    }
    if (!f.store->add_demonstrations("go", batch, std::nullopt).ok()) std::abort();
  }
  f.store.reset();  // checkpoint the WAL, so the size is the file's
  f.db_bytes = static_cast<double>(std::filesystem::file_size(path));
  f.store = std::move(SqliteStore::open({path}).value());
  return cache.emplace(n, std::move(f)).first->second;
}

void BM_FullTrainingRead(benchmark::State& state) {
  auto& f = filled(state.range(0));
  for (auto _ : state) {
    auto delta = f.store->training_delta(f.verb_id, 0);
    if (!delta.ok() || static_cast<std::int64_t>(delta->changed.size()) != state.range(0)) {
      state.SkipWithError("training_delta failed");
      break;
    }
    benchmark::DoNotOptimize(delta);
  }
  state.counters["db_bytes"] = f.db_bytes;
  state.counters["demos/s"] = benchmark::Counter(static_cast<double>(state.range(0)) * state.iterations(),
                                                 benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FullTrainingRead)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
}  // namespace verbd::storage

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  for (auto& [n, f] : verbd::storage::cache) {
    f.store.reset();
    std::filesystem::remove_all(f.dir);
  }
  return 0;
}
