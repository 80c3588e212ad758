#include "core/learn/knn.h"

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>

#include "core/learn/json_integer.h"

#include "core/learn/lcs.h"

namespace verbd {

std::string_view knn_vote_name(KnnVote v) { return v == KnnVote::kInverse ? "inverse" : "dudani"; }

std::optional<KnnVote> parse_knn_vote(std::string_view name) {
  if (name == "inverse") return KnnVote::kInverse;
  if (name == "dudani") return KnnVote::kDudani;
  return std::nullopt;
}

std::vector<ClassScore> knn_vote(std::vector<Neighbour> neighbours,
                                 const std::vector<std::string>& labels,
                                 const KnnOptions& options) {
  std::map<std::string, ClassScore> scores;
  for (const auto& l : labels) scores[l] = ClassScore{l, 0.0, 1.0};
  for (const auto& n : neighbours) {
    auto& s = scores[n.label];
    s.label = n.label;
    s.nearest = std::min(s.nearest, n.distance);
  }
  // Stable: equal distances keep the training order.
  std::stable_sort(neighbours.begin(), neighbours.end(),
                   [](const Neighbour& a, const Neighbour& b) { return a.distance < b.distance; });
  const std::size_t k = std::min<std::size_t>(neighbours.size(),
                                              static_cast<std::size_t>(std::max(1, options.k)));
  if (options.vote == KnnVote::kDudani && k > 0) {
    const double d1 = neighbours[0].distance, dk = neighbours[k - 1].distance;
    for (std::size_t i = 0; i < k; ++i) {
      const double d = neighbours[i].distance;
      scores[neighbours[i].label].votes += dk > d1 ? (dk - d) / (dk - d1) : 1.0;
    }
  } else {
    const bool exact = k > 0 && neighbours[0].distance <= 0.0;
    for (std::size_t i = 0; i < k; ++i) {
      const Neighbour& n = neighbours[i];
      if (exact) {
        if (n.distance <= 0.0) scores[n.label].votes += 1.0;
      } else {
        scores[n.label].votes += 1.0 / n.distance;
      }
    }
  }
  std::vector<ClassScore> ranking;
  for (auto& [_, s] : scores) ranking.push_back(s);
  std::sort(ranking.begin(), ranking.end(), [](const ClassScore& a, const ClassScore& b) {
    if (a.votes != b.votes) return a.votes > b.votes;
    if (a.nearest != b.nearest) return a.nearest < b.nearest;
    return a.label < b.label;
  });
  return ranking;
}

void KnnModel::add(std::string label, std::vector<TokenKey> sequence) {
  if (!std::binary_search(labels_.begin(), labels_.end(), label)) {
    labels_.insert(std::upper_bound(labels_.begin(), labels_.end(), label), label);
  }
  sequence_labels_.push_back(std::move(label));
  sequences_.push_back(std::move(sequence));
}

std::vector<ClassScore> KnnModel::classify(std::span<const TokenKey> sequence) const {
  if (sequences_.empty()) return {};
  const LcsIndex index(sequence);
  std::vector<Neighbour> neighbours;
  neighbours.reserve(sequences_.size());
  for (std::size_t i = 0; i < sequences_.size(); ++i) {
    const std::size_t l = index.lcs(sequences_[i]);
    neighbours.push_back({sequence_labels_[i], lcs_distance(l, sequence.size(), sequences_[i].size())});
  }
  return knn_vote(std::move(neighbours), labels_, options_);
}

nlohmann::json KnnModel::to_json(const SymbolTable& symbols) const {
  nlohmann::json items = nlohmann::json::array();
  for (std::size_t i = 0; i < sequences_.size(); ++i) {
    nlohmann::json toks = nlohmann::json::array();
    for (TokenKey t : sequences_[i]) toks.push_back(AllenToken::from_key(t).str(symbols));
    items.push_back({{"label", sequence_labels_[i]}, {"tokens", std::move(toks)}});
  }
  return {{"format", "verbd.knn/1"},
          {"k", options_.k},
          {"vote", knn_vote_name(options_.vote)},
          {"sequences", std::move(items)}};
}

Result<KnnModel> KnnModel::from_json(const nlohmann::json& j, SymbolTable& symbols) {
  try {
    if (!j.is_object() || j.value("format", "") != "verbd.knn/1") {
      return Error{"expected an object with \"format\": \"verbd.knn/1\"", "format"};
    }
    const auto vote = parse_knn_vote(j.value("vote", "inverse"));
    if (!vote) return Error{"must be \"dudani\" or \"inverse\"", "vote"};
    KnnModel m(KnnOptions{json_integer<std::int32_t>(j.at("k")), *vote});
    if (m.options_.k < 1) return Error{"must be at least 1", "k"};
    const auto& items = j.at("sequences");
    for (std::size_t i = 0; i < items.size(); ++i) {
      std::vector<TokenKey> seq;
      const auto& toks = items[i].at("tokens");
      for (std::size_t t = 0; t < toks.size(); ++t) {
        auto tok = parse_token(toks[t].get<std::string>(), symbols);
        if (!tok) {
          return Error{tok.error().message,
                       "sequences[" + std::to_string(i) + "].tokens[" + std::to_string(t) + "]"};
        }
        seq.push_back(tok->key());
      }
      m.add(items[i].at("label").get<std::string>(), std::move(seq));
    }
    return m;
  } catch (const nlohmann::json::exception& e) {
    return Error{std::string("malformed k-NN JSON: ") + e.what(), ""};
  }
}

}  // namespace verbd
