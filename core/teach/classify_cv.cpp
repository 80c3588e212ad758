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

#include "core/learn/contrast.h"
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
  std::vector<std::vector<TokenKey>> sequences;      // the signature's representation
  std::vector<std::vector<TokenKey>> knn_sequences;  // the k-NN's
  std::vector<std::int32_t> label;      // class index per episode
  std::vector<std::size_t> order;       // episodes in shuffled-per-class order
  std::vector<std::int32_t> fold;
};

// Predicted class per setting and test episode of one fold (`test` order).
using FoldPredictions = std::vector<std::vector<std::int32_t>>;

// `train` in training order.
FoldPredictions predict_signature(const Prepared& p, std::size_t classes,
                                  const std::vector<std::size_t>& train,
                                  const std::vector<std::size_t>& test,
                                  const std::vector<SignatureOptions>& settings) {
  // One training per distinct training option set; the views of every
  // setting trained that way share it.
  std::vector<std::pair<SignatureOptions, std::vector<Signature>>> trained;
  auto signatures_for = [&](const SignatureOptions& o) -> const std::vector<Signature>& {
    for (const auto& [options, sigs] : trained) {
      if (options.costs == o.costs && options.prune_every == o.prune_every &&
          options.prune_weight == o.prune_weight && options.keep_rows == o.keep_rows) {
        return sigs;
      }
    }
    std::vector<Signature> sigs(classes, Signature(o));
    for (std::size_t e : train) {
      (void)sigs[static_cast<std::size_t>(p.label[e])].update_within(p.sequences[e], kDefaultMaxAlignmentWork);
    }
    return trained.emplace_back(o, std::move(sigs)).second;
  };
  FoldPredictions predicted;
  for (const auto& setting : settings) {
    const auto& sigs = signatures_for(setting);
    std::vector<SignatureView> views;
    std::vector<std::int32_t> counts;
    for (const auto& s : sigs) {
      const SignatureView v = s.view(setting.test_fraction);
      views.emplace_back(v.keys(), v.weights(), setting.distance);
      counts.push_back(s.count());
    }
    if (setting.contrast) views = contrast_views(views, counts);
    auto& out = predicted.emplace_back();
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
      out.push_back(best);
    }
  }
  return predicted;
}

// The k-NN distance of every pair of episodes, row-major: each LCS once
// (it is symmetric), shared by every fold and setting.
std::vector<double> pairwise_distances(const Prepared& p, std::int32_t threads) {
  const std::size_t n = p.label.size();
  std::vector<double> d(n * n, 0.0);
  parallel_for(n, threads, [&](std::size_t e) {
    const LcsIndex index(p.knn_sequences[e]);
    for (std::size_t t = e + 1; t < n; ++t) {
      const double x = lcs_distance(index.lcs(p.knn_sequences[t]), p.knn_sequences[e].size(),
                                    p.knn_sequences[t].size());
      d[e * n + t] = x;
      d[t * n + e] = x;
    }
  });
  return d;
}

FoldPredictions predict_knn(const Prepared& p, const std::vector<double>& distance,
                            const std::vector<std::string>& classes,
                            const std::vector<std::size_t>& train,
                            const std::vector<std::size_t>& test,
                            const std::vector<KnnOptions>& settings) {
  const std::size_t n = p.label.size();
  FoldPredictions predicted(settings.size());
  for (std::size_t e : test) {
    // Training episodes in training order, as KnnModel sees them.
    std::vector<Neighbour> neighbours;
    for (std::size_t t : train) {
      neighbours.push_back({classes[static_cast<std::size_t>(p.label[t])], distance[e * n + t]});
    }
    for (std::size_t s = 0; s < settings.size(); ++s) {
      const auto ranking = knn_vote(neighbours, classes, settings[s]);
      const auto it = std::find(classes.begin(), classes.end(), ranking.front().label);
      predicted[s].push_back(static_cast<std::int32_t>(it - classes.begin()));
    }
  }
  return predicted;
}

// Mean and sample standard deviation of the fold accuracies.
void summarise(const std::vector<double>& folds, double& mean, double& sd) {
  double sum = 0;
  for (double a : folds) sum += a;
  const auto nf = static_cast<double>(folds.size());
  mean = nf > 0 ? sum / nf : 0.0;
  double var = 0;
  for (double a : folds) var += (a - mean) * (a - mean);
  sd = nf > 1 ? std::sqrt(var / (nf - 1)) : 0.0;
}

// Correct predictions of each setting.
std::vector<std::int32_t> correct(const Prepared& p, const FoldPredictions& predicted,
                                  const std::vector<std::size_t>& test) {
  std::vector<std::int32_t> right(predicted.size(), 0);
  for (std::size_t s = 0; s < predicted.size(); ++s) {
    for (std::size_t k = 0; k < test.size(); ++k) right[s] += predicted[s][k] == p.label[test[k]];
  }
  return right;
}

// The setting an inner cross-validation over `train` alone picks: the most
// accurate over kInnerFolds stratified inner folds; a tie goes to setting 0
// (the one asked for), else to the earliest in grid order. `predict(train,
// test)` gives every setting's predictions.
template <typename Predict>
std::size_t tune(const Prepared& p, const std::vector<std::size_t>& train, std::uint64_t seed,
                 std::size_t settings, Predict predict) {
  constexpr std::int32_t kInnerFolds = 5;
  std::vector<std::string> labels;
  for (std::size_t e : train) labels.push_back(std::to_string(p.label[e]));
  const auto inner = stratified_folds(labels, kInnerFolds, seed);
  std::vector<std::int64_t> right(settings, 0);
  for (std::int32_t g = 0; g < kInnerFolds; ++g) {
    std::vector<std::size_t> inner_train, inner_test;
    for (std::size_t i = 0; i < train.size(); ++i) {
      (inner[i] == g ? inner_test : inner_train).push_back(train[i]);
    }
    if (inner_test.empty() || inner_train.empty()) continue;
    const auto r = correct(p, predict(inner_train, inner_test), inner_test);
    for (std::size_t s = 0; s < settings; ++s) right[s] += r[s];
  }
  std::size_t best = 0;
  for (std::size_t s = 1; s < settings; ++s) {
    if (right[s] > right[best]) best = s;
  }
  return best;
}

}  // namespace

std::vector<KnnOptions> knn_sweep_grid() {
  std::vector<KnnOptions> grid;
  for (std::int32_t k : {1, 3, 5, 10, 20}) {
    for (KnnVote v : {KnnVote::kDudani, KnnVote::kInverse}) grid.push_back({k, v});
  }
  return grid;
}

std::vector<SignatureOptions> signature_sweep_grid(const SignatureOptions& trained,
                                                   std::optional<std::int32_t> only_prune_every) {
  std::vector<SignatureOptions> grid;
  for (std::int32_t prune_every : kSweepPruneEvery) {
    if (only_prune_every && *only_prune_every != prune_every) continue;
    for (bool contrast : {false, true}) {
      for (SignatureDistance d : {SignatureDistance::kCosine, SignatureDistance::kOriginal}) {
        for (double fraction : {0.0, 0.25, 0.5, 0.75}) {
          SignatureOptions o = trained;
          o.prune_every = prune_every;
          o.distance = d;
          o.test_fraction = fraction;
          o.contrast = contrast;
          grid.push_back(o);
        }
      }
    }
  }
  return grid;
}

std::string setting_name(const KnnOptions& o) {
  return "k=" + std::to_string(o.k) + " vote=" + std::string(knn_vote_name(o.vote));
}

std::string setting_name(const SignatureOptions& o) {
  std::ostringstream out;
  out << "prune_every=" << o.prune_every << " distance=" << signature_distance_name(o.distance)
      << " test_fraction=" << o.test_fraction;
  if (o.contrast) out << " contrast";
  return out.str();
}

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
  if (options.sequence.window < 0 || options.knn_sequence.window < 0) {
    return Error{"must be >= 0 (0 = unlimited)", "window"};
  }
  if (options.sequence.partners < 0 || options.knn_sequence.partners < 0) {
    return Error{"must be >= 0 (0 = unlimited)", "partners"};
  }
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

  // Each method's representation, built only when the method runs.
  auto runs = [&](const char* method) {
    return std::find(options.methods.begin(), options.methods.end(), method) != options.methods.end();
  };
  Prepared p;
  auto build = [&](std::vector<std::vector<TokenKey>>& out, const SequenceOptions& o) {
    out.resize(data.episodes.size());
    parallel_for(data.episodes.size(), threads, [&](std::size_t i) {
      out[i] = make_sequence(data.episodes[i].fluents, symbols, o).tokens;
    });
  };
  if (runs("signature")) build(p.sequences, options.sequence);
  if (runs("knn")) build(p.knn_sequences, options.knn_sequence);
  const auto& counted = runs("signature") ? p.sequences : p.knn_sequences;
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
    tokens += static_cast<double>(counted[i].size());
  }
  report.mean_tokens = data.episodes.empty() ? 0 : tokens / static_cast<double>(data.episodes.size());
  p.fold = stratified_folds(labels, options.folds, options.seed);
  p.order = shuffled_by_class(labels, options.seed);

  const std::size_t nclasses = report.classes.size();
  std::vector<std::vector<std::size_t>> test(static_cast<std::size_t>(options.folds));
  for (std::size_t e : p.order) test[static_cast<std::size_t>(p.fold[e])].push_back(e);

  // Setting 0 is the one asked for; a sweep adds the grid after it.
  std::vector<KnnOptions> knn_settings = {options.knn};
  std::vector<SignatureOptions> signature_settings = {options.signature};
  if (options.sweep || options.tune) {
    for (const auto& o : knn_sweep_grid()) knn_settings.push_back(o);
    for (const auto& o : signature_sweep_grid(options.signature, options.sweep_prune_every)) {
      signature_settings.push_back(o);
    }
  }

  for (const auto& method : options.methods) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool signature = method == "signature";
    std::vector<double> distance;
    if (!signature) distance = pairwise_distances(p, threads);
    auto predict = [&](const std::vector<std::size_t>& train, const std::vector<std::size_t>& tst) {
      return signature ? predict_signature(p, nclasses, train, tst, signature_settings)
                       : predict_knn(p, distance, report.classes, train, tst, knn_settings);
    };
    std::vector<FoldPredictions> predicted(test.size());
    std::vector<std::size_t> chosen(test.size(), 0);  // the setting each fold's figures are of
    parallel_for(test.size(), threads, [&](std::size_t f) {
      std::vector<std::size_t> train;
      for (std::size_t e : p.order) {
        if (p.fold[e] != static_cast<std::int32_t>(f)) train.push_back(e);
      }
      predicted[f] = predict(train, test[f]);
      if (options.tune) {
        chosen[f] = tune(p, train, options.seed, predicted[f].size(), predict);
      }
    });
    MethodReport m;
    m.method = method;
    m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::size_t settings = signature ? signature_settings.size() : knn_settings.size();
    for (std::size_t s = 0; s < settings; ++s) {
      std::vector<double> fold_accuracy;
      for (std::size_t f = 0; f < test.size(); ++f) {
        if (test[f].empty()) continue;
        const std::size_t used = s == 0 ? chosen[f] : s;
        std::int32_t right = 0;
        for (std::size_t k = 0; k < test[f].size(); ++k) {
          right += predicted[f][used][k] == p.label[test[f][k]] ? 1 : 0;
        }
        fold_accuracy.push_back(static_cast<double>(right) / static_cast<double>(test[f].size()));
      }
      if (s == 0) {
        m.fold_accuracy = fold_accuracy;
        summarise(fold_accuracy, m.accuracy, m.std);
      } else if (options.sweep) {
        SettingReport r;
        r.setting = signature ? setting_name(signature_settings[s]) : setting_name(knn_settings[s]);
        summarise(fold_accuracy, r.accuracy, r.std);
        m.sweep.push_back(std::move(r));
      }
    }
    m.confusion.assign(nclasses, std::vector<std::int32_t>(nclasses, 0));
    for (std::size_t f = 0; f < test.size(); ++f) {
      for (std::size_t k = 0; k < test[f].size(); ++k) {
        const std::size_t e = test[f][k];
        const auto truth = static_cast<std::size_t>(p.label[e]);
        const auto pred = static_cast<std::size_t>(predicted[f][chosen[f]][k]);
        ++m.confusion[truth][pred];
        if (truth != pred) {
          m.misclassified.push_back(
              {data.episodes[e].id, report.classes[truth], report.classes[pred]});
        }
      }
    }
    if (options.tune) {
      for (std::size_t f = 0; f < test.size(); ++f) {
        m.tuned.push_back(signature ? setting_name(signature_settings[chosen[f]])
                                    : setting_name(knn_settings[chosen[f]]));
      }
    }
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
    if (!m.tuned.empty()) methods[m.method]["tuned"] = m.tuned;
    if (!m.sweep.empty()) {
      nlohmann::json sweep = nlohmann::json::array();
      for (const auto& r : m.sweep) {
        sweep.push_back({{"setting", r.setting}, {"accuracy", r.accuracy}, {"std", r.std}});
      }
      methods[m.method]["sweep"] = std::move(sweep);
    }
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
    if (!m.tuned.empty()) {
      std::map<std::string, int> count;
      for (const auto& t : m.tuned) ++count[t];
      out << "tuned per fold by inner cross-validation:";
      for (const auto& [setting, n] : count) out << "  " << setting << " (" << n << ")";
      out << "\n";
    }
    if (!m.sweep.empty()) out << "sweep (same folds):\n";
    for (const auto& x : m.sweep) {
      out << "  " << std::left << std::setw(36) << x.setting << std::right << std::setprecision(2)
          << std::setw(7) << 100 * x.accuracy << " % (sd " << 100 * x.std << ")\n";
    }
  }
  return out.str();
}

}  // namespace verbd
