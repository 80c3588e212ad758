#include "core/teach/classify_cv.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "core/learn/lcs.h"
#include "core/qual/random.h"

namespace verbd {

std::vector<std::size_t> shuffled_by_class(const std::vector<std::string>& labels,
                                           std::uint64_t seed) {
  std::map<std::string, std::vector<std::size_t>> by_class;
  for (std::size_t i = 0; i < labels.size(); ++i) by_class[labels[i]].push_back(i);
  Rng rng(seed);
  std::vector<std::size_t> order;
  order.reserve(labels.size());
  for (auto& [_, members] : by_class) {
    rng.shuffle(members);
    order.insert(order.end(), members.begin(), members.end());
  }
  return order;
}

std::vector<std::int32_t> stratified_folds(const std::vector<std::string>& labels,
                                           std::int32_t folds, std::uint64_t seed) {
  std::vector<std::int32_t> fold(labels.size(), 0);
  if (folds < 1) return fold;  // precondition folds >= 1; do not divide by zero
  std::int64_t deal = 0;
  for (std::size_t i : shuffled_by_class(labels, seed)) {
    fold[i] = static_cast<std::int32_t>(deal++ % folds);
  }
  return fold;
}

namespace {

// Runs task(i) for i in [0, n) on up to `threads` threads.
template <typename F>
void parallel_for(std::size_t n, std::int32_t threads, F task) {
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < n; i = next++) task(i);
  };
  const std::size_t t = std::min<std::size_t>(n, static_cast<std::size_t>(std::max(1, threads)));
  std::vector<std::thread> pool;
  for (std::size_t k = 1; k < t; ++k) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
}

struct Prepared {
  std::vector<std::vector<TokenKey>> sequences;
  std::vector<std::int32_t> label;      // class index per episode
  std::vector<std::size_t> order;       // episodes in shuffled-per-class order
  std::vector<std::int32_t> fold;
};

// Predicted class per test episode of one fold, in `test` order.
std::vector<std::int32_t> run_signature_fold(const Prepared& p, std::size_t classes,
                                             std::int32_t f, const std::vector<std::size_t>& test,
                                             const SignatureOptions& options) {
  std::vector<Signature> sigs(classes, Signature(options));
  for (std::size_t e : p.order) {
    if (p.fold[e] != f) sigs[static_cast<std::size_t>(p.label[e])].update(p.sequences[e]);
  }
  std::vector<SignatureView> views;
  for (const auto& s : sigs) views.push_back(s.view());
  std::vector<std::int32_t> predicted;
  for (std::size_t e : test) {
    std::int32_t best = 0;
    double best_d = 2.0;
    for (std::size_t c = 0; c < classes; ++c) {
      if (sigs[c].count() == 0) continue;
      const double d = views[c].distance(p.sequences[e]);
      if (d < best_d) {
        best_d = d;
        best = static_cast<std::int32_t>(c);
      }
    }
    predicted.push_back(best);
  }
  return predicted;
}

std::vector<std::int32_t> run_knn_fold(const Prepared& p, const std::vector<std::string>& classes,
                                       std::int32_t f, const std::vector<std::size_t>& test,
                                       const KnnOptions& options) {
  std::vector<std::int32_t> predicted;
  for (std::size_t e : test) {
    const LcsIndex index(p.sequences[e]);
    std::vector<Neighbour> neighbours;
    for (std::size_t t : p.order) {
      if (p.fold[t] == f) continue;
      const std::size_t l = index.lcs(p.sequences[t]);
      neighbours.push_back({classes[static_cast<std::size_t>(p.label[t])],
                            lcs_distance(l, p.sequences[e].size(), p.sequences[t].size())});
    }
    const auto ranking = knn_vote(std::move(neighbours), classes, options);
    const auto it = std::find(classes.begin(), classes.end(), ranking.front().label);
    predicted.push_back(static_cast<std::int32_t>(it - classes.begin()));
  }
  return predicted;
}

}  // namespace

Result<CvReport> classify_cv(const Dataset& data, const SymbolTable& symbols,
                             const CvOptions& options) {
  if (options.folds < 2) return Error{"must be at least 2", "folds"};
  if (static_cast<std::size_t>(options.folds) > data.episodes.size()) {
    return Error{"more folds (" + std::to_string(options.folds) + ") than episodes (" +
                     std::to_string(data.episodes.size()) + ")",
                 "folds"};
  }
  if (options.methods.empty()) return Error{"no method given", "method"};
  for (const auto& m : options.methods) {
    if (std::find(kCvMethods.begin(), kCvMethods.end(), m) == kCvMethods.end()) {
      return Error{"unknown method '" + m + "' (known: signature, knn)", "method"};
    }
  }
  if (options.sequence.window < 0) return Error{"must be >= 0 (0 = unlimited)", "window"};
  if (options.knn.k < 1) return Error{"must be at least 1", "k"};
  if (!(options.signature.test_fraction >= 0.0 && options.signature.test_fraction <= 1.0)) {
    return Error{"must be a fraction in [0, 1]", "test_fraction"};
  }

  CvReport report;
  report.dataset = data.name;
  report.classes = data.classes;
  std::sort(report.classes.begin(), report.classes.end());
  report.instances = static_cast<std::int32_t>(data.episodes.size());
  report.folds = options.folds;

  const std::int32_t threads =
      options.threads > 0 ? options.threads
                          : static_cast<std::int32_t>(std::max(1u, std::thread::hardware_concurrency()));

  Prepared p;
  p.sequences.resize(data.episodes.size());
  parallel_for(data.episodes.size(), threads, [&](std::size_t i) {
    p.sequences[i] = make_sequence(data.episodes[i].fluents, symbols, options.sequence).tokens;
  });
  std::vector<std::string> labels;
  double tokens = 0;
  for (std::size_t i = 0; i < data.episodes.size(); ++i) {
    const auto& l = data.episodes[i].label;
    const auto it = std::find(report.classes.begin(), report.classes.end(), l);
    if (it == report.classes.end()) {
      return Error{"episode " + data.episodes[i].id + " has label '" + l +
                       "', which is not among the data set's classes",
                   "episodes[" + std::to_string(i) + "]"};
    }
    p.label.push_back(static_cast<std::int32_t>(it - report.classes.begin()));
    labels.push_back(l);
    tokens += static_cast<double>(p.sequences[i].size());
  }
  report.mean_tokens = data.episodes.empty() ? 0 : tokens / static_cast<double>(data.episodes.size());
  p.fold = stratified_folds(labels, options.folds, options.seed);
  p.order = shuffled_by_class(labels, options.seed);

  const std::size_t nclasses = report.classes.size();
  std::vector<std::vector<std::size_t>> test(static_cast<std::size_t>(options.folds));
  for (std::size_t e : p.order) test[static_cast<std::size_t>(p.fold[e])].push_back(e);

  for (const auto& method : options.methods) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::vector<std::int32_t>> predicted(test.size());
    parallel_for(test.size(), threads, [&](std::size_t f) {
      const auto fi = static_cast<std::int32_t>(f);
      predicted[f] = method == "signature"
                         ? run_signature_fold(p, nclasses, fi, test[f], options.signature)
                         : run_knn_fold(p, report.classes, fi, test[f], options.knn);
    });
    MethodReport m;
    m.method = method;
    m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    m.confusion.assign(nclasses, std::vector<std::int32_t>(nclasses, 0));
    for (std::size_t f = 0; f < test.size(); ++f) {
      std::int32_t right = 0;
      for (std::size_t k = 0; k < test[f].size(); ++k) {
        const std::size_t e = test[f][k];
        const auto truth = static_cast<std::size_t>(p.label[e]);
        const auto pred = static_cast<std::size_t>(predicted[f][k]);
        ++m.confusion[truth][pred];
        if (truth == pred) {
          ++right;
        } else {
          m.misclassified.push_back(
              {data.episodes[e].id, report.classes[truth], report.classes[pred]});
        }
      }
      if (!test[f].empty()) {
        m.fold_accuracy.push_back(static_cast<double>(right) / static_cast<double>(test[f].size()));
      }
    }
    double sum = 0;
    for (double a : m.fold_accuracy) sum += a;
    const auto nf = static_cast<double>(m.fold_accuracy.size());
    m.accuracy = sum / nf;
    double var = 0;
    for (double a : m.fold_accuracy) var += (a - m.accuracy) * (a - m.accuracy);
    m.std = nf > 1 ? std::sqrt(var / (nf - 1)) : 0.0;
    report.methods.push_back(std::move(m));
  }
  return report;
}

nlohmann::json to_json(const CvReport& r) {
  nlohmann::json methods = nlohmann::json::object();
  for (const auto& m : r.methods) {
    nlohmann::json mis = nlohmann::json::array();
    for (const auto& x : m.misclassified) {
      mis.push_back({{"id", x.id}, {"truth", x.truth}, {"predicted", x.predicted}});
    }
    methods[m.method] = {{"accuracy", m.accuracy},         {"std", m.std},
                         {"seconds", m.seconds},           {"fold_accuracy", m.fold_accuracy},
                         {"confusion", m.confusion},       {"misclassified", std::move(mis)}};
  }
  return {{"dataset", r.dataset},     {"classes", r.classes},
          {"instances", r.instances}, {"folds", r.folds},
          {"mean_tokens", r.mean_tokens}, {"methods", std::move(methods)}};
}

std::string to_text(const CvReport& r) {
  std::ostringstream out;
  out << std::fixed;
  out << "dataset " << r.dataset << ": " << r.instances << " episodes, " << r.classes.size()
      << " classes, " << r.folds << "-fold cross-validation, mean sequence length "
      << std::setprecision(1) << r.mean_tokens << " tokens\n";
  std::size_t width = 9;
  for (const auto& c : r.classes) width = std::max(width, c.size() + 1);
  for (const auto& m : r.methods) {
    out << "\n" << m.method << ": accuracy " << std::setprecision(2) << 100 * m.accuracy << " % (sd "
        << 100 * m.std << "), " << std::setprecision(2) << m.seconds << " s\n";
    out << std::setw(static_cast<int>(width)) << "truth\\pred";
    for (const auto& c : r.classes) out << std::setw(static_cast<int>(width)) << c;
    out << "\n";
    for (std::size_t t = 0; t < r.classes.size(); ++t) {
      out << std::setw(static_cast<int>(width)) << r.classes[t];
      for (std::size_t q = 0; q < r.classes.size(); ++q) {
        out << std::setw(static_cast<int>(width)) << m.confusion[t][q];
      }
      out << "\n";
    }
  }
  return out.str();
}

}  // namespace verbd
