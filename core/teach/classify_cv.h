// The classification experiment: stratified k-fold cross-validation of the
// signature classifier and the k-NN baseline on a labelled fluent data set
// (Kerr's ww3d and handwriting sets, or generated ones).
//
// Folds: each class's episodes are shuffled with the seed and dealt
// round-robin into the folds (the deal continues across classes, so folds
// differ in size by at most one). Each training fold's signatures are trained
// in that shuffled order. Folds run in parallel on `threads` threads; the
// results do not depend on the thread count. Thread-safe: classify_cv() only
// reads its arguments.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/learn/knn.h"
#include "core/learn/signature.h"
#include "core/learn/training.h"
#include "core/qual/allen.h"
#include "core/qual/episode.h"
#include "core/qual/result.h"

namespace verbd {

struct CvOptions {
  std::int32_t folds = 10;
  std::uint64_t seed = 1;
  SequenceOptions sequence;  // the signature's Allen window and partners
  SequenceOptions knn_sequence = default_knn_sequence_options();  // the k-NN's
  std::vector<std::string> methods = {"signature", "knn"};
  SignatureOptions signature = default_signature_options();  // what the daemon trains
  KnnOptions knn;
  std::int32_t threads = 0;  // 0 = all cores
  // Also score every setting of the fixed grids below on the same folds
  // (MethodReport::sweep): the evidence the defaults are chosen on.
  bool sweep = false;
  // Restricts the signature grid to this periodic pruning (the pool runner
  // runs each pruning's training in a child process of its own, so a slow one
  // cannot take the others' results with it).
  std::optional<std::int32_t> sweep_prune_every;
  // Let each outer fold's setting be chosen from the grids by a 5-fold inner
  // cross-validation over that fold's training episodes alone (the test fold
  // is never seen); ties go to the setting asked for.
  bool tune = false;
};

// The grids a sweep scores. Each is fixed here, in advance of any result:
// k-NN: k in {1, 3, 5, 10, 20} x vote in {dudani, inverse}; signature:
// periodic pruning every 10 or never x contrast off/on x distance in
// {cosine, original} x test-time fraction in {0, 0.25, 0.5, 0.75} (the
// signatures are trained once per fold and pruning setting; the rest only
// changes the test-time view).
std::vector<KnnOptions> knn_sweep_grid();
inline constexpr std::int32_t kSweepPruneEvery[] = {10, 0};
std::vector<SignatureOptions> signature_sweep_grid(
    const SignatureOptions& trained, std::optional<std::int32_t> only_prune_every = std::nullopt);
std::string setting_name(const KnnOptions& o);
std::string setting_name(const SignatureOptions& o);

struct SettingReport {
  std::string setting;  // e.g. "k=10 vote=dudani"
  double accuracy = 0;
  double std = 0;
};

struct Misclassified {
  std::string id, truth, predicted;
};

struct MethodReport {
  std::string method;
  double accuracy = 0;  // mean of the fold accuracies
  double std = 0;       // their sample standard deviation
  std::vector<double> fold_accuracy;
  // confusion[t][p]: episodes of class t predicted as class p (class order as
  // CvReport::classes).
  std::vector<std::vector<std::int32_t>> confusion;
  std::vector<Misclassified> misclassified;
  double seconds = 0;  // wall time of this method's folds
  std::vector<SettingReport> sweep;  // with CvOptions::sweep: every grid setting
  std::vector<std::string> tuned;    // with CvOptions::tune: the setting of each fold
};

struct CvReport {
  std::string dataset;
  std::vector<std::string> classes;
  std::int32_t instances = 0;
  std::int32_t folds = 0;
  double mean_tokens = 0;  // mean qualitative-sequence length (the signature's, else the k-NN's)
  std::vector<MethodReport> methods;
};

// The methods this experiment knows.
inline const std::vector<std::string> kCvMethods = {"signature", "knn"};

// The episode indices, class by class (classes in name order), each class's
// episodes shuffled with the seed.
std::vector<std::size_t> shuffled_by_class(const std::vector<std::string>& labels,
                                           std::uint64_t seed);

// Fold index for each episode (stratified, seeded, round-robin).
std::vector<std::int32_t> stratified_folds(const std::vector<std::string>& labels,
                                           std::int32_t folds, std::uint64_t seed);

Result<CvReport> classify_cv(const Dataset& data, const SymbolTable& symbols,
                             const CvOptions& options);

nlohmann::json to_json(const CvReport& report);
std::string to_text(const CvReport& report);

}  // namespace verbd
