// Benchmarks of the qualitative core on generated long episodes (and on the
// authors' ww3d data when present):
//   BM_KnnDistance        one k-NN (bit-parallel LCS) distance, n × n tokens
//   BM_SignatureDistance  one weighted alignment (matched weight), n × n
//   BM_SignatureUpdate    one signature update (alignment with traceback)
//   BM_ClassifySix        one episode against 6 trained signatures
//   BM_Ww3dCv             the 10-fold CV of ww3d, both methods
//   BM_MocapSignatureTraining  one class signature of kerr/mocap (~556 000
//                         tokens per episode) trained on 10 episodes as a CV
//                         fold trains it (its options): 9 alignments with
//                         traceback, a prune
//   BM_MocapSignatureDistance  that signature's view against a held-out episode
//   BM_LongCv             10-fold CV of 120 generated episodes of ~20 000 and
//                         ~25 000 tokens (issue #18's set)
// Counters: cells/s is DP cells (n·m) per second.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>
#include <map>

#include "core/learn/lcs.h"
#include "core/learn/signature.h"
#include "core/qual/lisp_reader.h"
#include "core/teach/classify_cv.h"
#include "core/teach/synthetic.h"

namespace verbd {
namespace {

struct LongPair {
  std::vector<TokenKey> a, b;
};

// Two same-class episodes of about n tokens each.
LongPair long_pair(std::int32_t n) {
  SymbolTable symbols;
  LongDatasetOptions o;
  o.classes = 1;
  o.per_class = 2;
  o.target_tokens = n;
  const Dataset d = make_long_dataset(symbols, o);
  return {make_sequence(d.episodes[0].fluents, symbols).tokens,
          make_sequence(d.episodes[1].fluents, symbols).tokens};
}

void set_cells(benchmark::State& state, std::size_t n, std::size_t m) {
  state.counters["tokens_a"] = static_cast<double>(n);
  state.counters["tokens_b"] = static_cast<double>(m);
  state.counters["cells/s"] = benchmark::Counter(static_cast<double>(n) * static_cast<double>(m),
                                                 benchmark::Counter::kIsIterationInvariantRate);
}

void BM_KnnDistance(benchmark::State& state) {
  const LongPair p = long_pair(static_cast<std::int32_t>(state.range(0)));
  for (auto _ : state) {
    benchmark::DoNotOptimize(lcs_distance(lcs_length(p.a, p.b), p.a.size(), p.b.size()));
  }
  set_cells(state, p.a.size(), p.b.size());
}
BENCHMARK(BM_KnnDistance)->Arg(1000)->Arg(20000)->Arg(50000)->Unit(benchmark::kMillisecond);

void BM_SignatureDistance(benchmark::State& state) {
  const LongPair p = long_pair(static_cast<std::int32_t>(state.range(0)));
  const std::vector<std::int32_t> w(p.a.size(), 3);
  for (auto _ : state) benchmark::DoNotOptimize(matched_weight(p.a, w, p.b));
  set_cells(state, p.a.size(), p.b.size());
}
BENCHMARK(BM_SignatureDistance)->Arg(1000)->Arg(20000)->Arg(50000)->Unit(benchmark::kMillisecond);

void BM_SignatureUpdate(benchmark::State& state) {
  const LongPair p = long_pair(static_cast<std::int32_t>(state.range(0)));
  for (auto _ : state) {
    Signature s;
    s.update(p.a);
    s.update(p.b);
    benchmark::DoNotOptimize(s.tokens().size());
  }
  set_cells(state, p.a.size(), p.b.size());
}
BENCHMARK(BM_SignatureUpdate)->Arg(1000)->Arg(20000)->Unit(benchmark::kMillisecond);

void BM_ClassifySix(benchmark::State& state) {
  SymbolTable symbols;
  LongDatasetOptions o;
  o.per_class = 11;
  o.target_tokens = static_cast<std::int32_t>(state.range(0));
  const Dataset d = make_long_dataset(symbols, o);
  std::vector<SignatureView> views;
  std::vector<TokenKey> query;
  for (std::int32_t c = 0; c < o.classes; ++c) {
    Signature s;
    for (std::int32_t k = 0; k < 10; ++k) {
      s.update(make_sequence(d.episodes[static_cast<std::size_t>(c * 11 + k)].fluents, symbols).tokens);
    }
    views.push_back(s.view());
  }
  query = make_sequence(d.episodes[10].fluents, symbols).tokens;
  for (auto _ : state) {
    double best = 2;
    for (const auto& v : views) best = std::min(best, v.distance(query));
    benchmark::DoNotOptimize(best);
  }
  state.counters["query_tokens"] = static_cast<double>(query.size());
}
BENCHMARK(BM_ClassifySix)->Arg(1500)->Arg(20000)->Unit(benchmark::kMillisecond);

void BM_Ww3dCv(benchmark::State& state) {
  const std::string dir = std::string(VERBD_SHARED_DATA) + "/kerr/ww3d";
  if (!std::filesystem::is_directory(dir)) {
    state.SkipWithError(("authors' data not found at " + dir + ": skipped").c_str());
    return;
  }
  SymbolTable symbols;
  const Dataset d = read_kerr_dir(dir, symbols).value();
  for (auto _ : state) {
    auto r = classify_cv(d, symbols, CvOptions{}).value();
    state.counters["signature_acc"] = r.methods[0].accuracy;
    state.counters["knn_acc"] = r.methods[1].accuracy;
  }
}
BENCHMARK(BM_Ww3dCv)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

// The largest class of kerr/mocap, at most 11 episodes (the CV's signature
// sequences), or empty when the authors' data is absent.
std::vector<std::vector<TokenKey>> mocap_class() {
  const std::string dir = std::string(VERBD_SHARED_DATA) + "/kerr/mocap";
  if (!std::filesystem::is_directory(dir)) return {};
  SymbolTable symbols;
  const Dataset d = read_kerr_dir(dir, symbols).value();
  std::map<std::string, std::size_t> size;
  for (const auto& e : d.episodes) ++size[e.label];
  const std::string label =
      std::max_element(size.begin(), size.end(), [](const auto& a, const auto& b) {
        return a.second < b.second;
      })->first;
  std::vector<std::vector<TokenKey>> out;
  for (const auto& e : d.episodes) {
    if (e.label != label || out.size() == 11) continue;
    out.push_back(make_sequence(e.fluents, symbols, CvOptions{}.sequence).tokens);
  }
  return out;
}

void BM_MocapSignatureTraining(benchmark::State& state) {
  const auto episodes = mocap_class();
  if (episodes.empty()) {
    state.SkipWithError("authors' data (kerr/mocap) not found: skipped");
    return;
  }
  for (auto _ : state) {
    Signature s(CvOptions{}.signature);
    for (std::size_t k = 0; k + 1 < episodes.size(); ++k) s.update(episodes[k]);
    state.counters["signature_tokens"] = static_cast<double>(s.tokens().size());
  }
  state.counters["tokens"] = static_cast<double>(episodes[0].size());
  state.counters["episodes"] = static_cast<double>(episodes.size() - 1);
}
BENCHMARK(BM_MocapSignatureTraining)->Unit(benchmark::kSecond)->Iterations(1);

void BM_MocapSignatureDistance(benchmark::State& state) {
  const auto episodes = mocap_class();
  if (episodes.empty()) {
    state.SkipWithError("authors' data (kerr/mocap) not found: skipped");
    return;
  }
  Signature s(CvOptions{}.signature);
  for (std::size_t k = 0; k + 1 < episodes.size(); ++k) s.update(episodes[k]);
  const SignatureView view = s.view();
  for (auto _ : state) benchmark::DoNotOptimize(view.distance(episodes.back()));
  state.counters["view_tokens"] = static_cast<double>(view.size());
}
BENCHMARK(BM_MocapSignatureDistance)->Unit(benchmark::kMillisecond);

void BM_LongCv(benchmark::State& state) {
  SymbolTable symbols;
  LongDatasetOptions o;
  o.per_class = 20;
  o.target_tokens = static_cast<std::int32_t>(state.range(0));
  const Dataset d = make_long_dataset(symbols, o);
  for (auto _ : state) {
    auto r = classify_cv(d, symbols, CvOptions{}).value();
    state.counters["signature_acc"] = r.methods[0].accuracy;
    state.counters["knn_acc"] = r.methods[1].accuracy;
    state.counters["signature_s"] = r.methods[0].seconds;
    state.counters["knn_s"] = r.methods[1].seconds;
    state.counters["mean_tokens"] = r.mean_tokens;
  }
}
BENCHMARK(BM_LongCv)->Arg(20000)->Arg(25000)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace
}  // namespace verbd

BENCHMARK_MAIN();
