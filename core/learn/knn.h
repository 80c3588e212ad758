// k-nearest-neighbour baseline over qualitative sequences: distance
// 1 − 2·LCS/(n1+n2) (lcs.h); the k nearest training sequences vote.
//   kInverse  (the original) weight 1/d; when some of the k nearest are at
//             distance 0, only those vote, one vote each.
//   kDudani   (default) Dudani's distance-weighted rule: weight
//             (d_k − d)/(d_k − d_1), 1 for all when d_k == d_1. It is
//             invariant to the offset and scale of the distances: LCS
//             distances between episodes crowd into a narrow band, where 1/d
//             is almost a plain majority vote.
// Ranking ties are broken by the nearest distance, then by label. Ties for
// the k-th place go to the earlier training sequence.
//
// A KnnModel is a value; classify() is const and thread-safe.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/qual/allen.h"
#include "core/qual/result.h"

namespace verbd {

enum class KnnVote : std::uint8_t { kInverse, kDudani };

std::string_view knn_vote_name(KnnVote v);  // "inverse", "dudani"
std::optional<KnnVote> parse_knn_vote(std::string_view name);

struct KnnOptions {
  std::int32_t k = 10;
  KnnVote vote = KnnVote::kDudani;
};

struct ClassScore {
  std::string label;
  double votes = 0;       // the weighted vote (0 for classes outside the k nearest)
  double nearest = 1.0;   // distance of the class's nearest training sequence
};

// One neighbour of a query: its label and distance.
struct Neighbour {
  std::string label;
  double distance = 1.0;
};

// The vote over neighbours given in any order; `labels` lists every class so
// each appears in the ranking. Best first.
std::vector<ClassScore> knn_vote(std::vector<Neighbour> neighbours,
                                 const std::vector<std::string>& labels, const KnnOptions& options);

class KnnModel {
 public:
  explicit KnnModel(KnnOptions options = {}) : options_(options) {}

  void add(std::string label, std::vector<TokenKey> sequence);
  std::size_t size() const { return sequences_.size(); }
  const std::vector<std::string>& labels() const { return labels_; }

  // Ranking of every label, best first; empty when the model is empty.
  std::vector<ClassScore> classify(std::span<const TokenKey> sequence) const;

  nlohmann::json to_json(const SymbolTable& symbols) const;
  static Result<KnnModel> from_json(const nlohmann::json& j, SymbolTable& symbols);

 private:
  KnnOptions options_;
  std::vector<std::string> labels_;           // distinct, sorted
  std::vector<std::string> sequence_labels_;  // one per training sequence
  std::vector<std::vector<TokenKey>> sequences_;
};

}  // namespace verbd
