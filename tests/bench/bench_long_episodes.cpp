// Cost of classification against episode length (issue #18): generated long
// episodes (core/teach/synthetic.h) of about 10^3, 10^4 and 10^5 Allen tokens.
//   BM_SignatureTraining  one class signature trained on 10 same-class episodes
//                         (9 alignments with traceback and one periodic prune)
//   BM_SignatureDistance  that signature's test-time view against a held-out
//                         episode of the class (one weighted LCS)
//   BM_KnnLcs             one k-NN LCS of two same-class episodes
// Counters: tokens (mean episode length), peak_heap_MB (the most heap held at
// once during one iteration above what was held before it: this binary counts
// every operator new and delete), and, for training, the final signature's size.
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>

#include "core/learn/lcs.h"
#include "core/learn/signature.h"
#include "core/teach/synthetic.h"

namespace {

std::atomic<std::size_t> g_live{0};
std::atomic<std::size_t> g_peak{0};

void note_alloc(void* p) {
  const std::size_t live = g_live.fetch_add(malloc_usable_size(p)) + malloc_usable_size(p);
  std::size_t peak = g_peak.load();
  while (live > peak && !g_peak.compare_exchange_weak(peak, live)) {
  }
}

}  // namespace

// This file replaces the global operator new and delete, so GCC's check that
// free() only releases malloc()'s memory does not apply.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

void* operator new(std::size_t n) {
  void* p = std::malloc(std::max<std::size_t>(n, 1));
  if (p == nullptr) throw std::bad_alloc();
  note_alloc(p);
  return p;
}
void operator delete(void* p) noexcept {
  if (p == nullptr) return;
  g_live.fetch_sub(malloc_usable_size(p));
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept { operator delete(p); }

namespace verbd {
namespace {

// Peak heap above the current level, from now until peak_mb().
struct HeapPeak {
  std::size_t base = g_live.load();
  HeapPeak() { g_peak.store(base); }
  double peak_mb() const { return static_cast<double>(g_peak.load() - base) / (1024.0 * 1024.0); }
};

constexpr std::int32_t kTrain = 10;

// kTrain + 1 episodes of one class, about n tokens each (window 5).
std::vector<std::vector<TokenKey>> episodes(std::int32_t n) {
  SymbolTable symbols;
  LongDatasetOptions o;
  o.classes = 1;
  o.per_class = kTrain + 1;
  o.target_tokens = n;
  const Dataset d = make_long_dataset(symbols, o);
  std::vector<std::vector<TokenKey>> out;
  for (const auto& e : d.episodes) out.push_back(make_sequence(e.fluents, symbols).tokens);
  return out;
}

double mean_tokens(const std::vector<std::vector<TokenKey>>& eps) {
  double sum = 0;
  for (const auto& e : eps) sum += static_cast<double>(e.size());
  return sum / static_cast<double>(eps.size());
}

Signature train(const std::vector<std::vector<TokenKey>>& eps) {
  Signature s;
  for (std::int32_t k = 0; k < kTrain; ++k) s.update(eps[static_cast<std::size_t>(k)]);
  return s;
}

void BM_SignatureTraining(benchmark::State& state) {
  const auto eps = episodes(static_cast<std::int32_t>(state.range(0)));
  double peak = 0;
  std::size_t size = 0;
  for (auto _ : state) {
    const HeapPeak h;
    const Signature s = train(eps);
    size = s.tokens().size();
    peak = std::max(peak, h.peak_mb());
  }
  state.counters["tokens"] = mean_tokens(eps);
  state.counters["signature_tokens"] = static_cast<double>(size);
  state.counters["peak_heap_MB"] = peak;
}
BENCHMARK(BM_SignatureTraining)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);

void BM_SignatureDistance(benchmark::State& state) {
  const auto eps = episodes(static_cast<std::int32_t>(state.range(0)));
  const SignatureView view = train(eps).view();
  const auto& query = eps.back();
  double peak = 0;
  for (auto _ : state) {
    const HeapPeak h;
    benchmark::DoNotOptimize(view.distance(query));
    peak = std::max(peak, h.peak_mb());
  }
  state.counters["tokens"] = mean_tokens(eps);
  state.counters["view_tokens"] = static_cast<double>(view.size());
  state.counters["peak_heap_MB"] = peak;
}
BENCHMARK(BM_SignatureDistance)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);

void BM_KnnLcs(benchmark::State& state) {
  const auto eps = episodes(static_cast<std::int32_t>(state.range(0)));
  double peak = 0;
  for (auto _ : state) {
    const HeapPeak h;
    const LcsIndex index(eps[0]);
    benchmark::DoNotOptimize(index.lcs(eps[1]));
    peak = std::max(peak, h.peak_mb());
  }
  state.counters["tokens"] = mean_tokens(eps);
  state.counters["peak_heap_MB"] = peak;
}
BENCHMARK(BM_KnnLcs)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace verbd

BENCHMARK_MAIN();
