#include "core/learn/signature.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/learn/json_integer.h"

namespace verbd {

std::string_view signature_distance_name(SignatureDistance d) {
  return d == SignatureDistance::kOriginal ? "original" : "cosine";
}

std::optional<SignatureDistance> parse_signature_distance(std::string_view name) {
  if (name == "original") return SignatureDistance::kOriginal;
  if (name == "cosine") return SignatureDistance::kCosine;
  return std::nullopt;
}

SignatureView::SignatureView(std::vector<TokenKey> keys, std::vector<std::int32_t> weights,
                             SignatureDistance measure)
    : keys_(std::move(keys)), weights_(std::move(weights)), measure_(measure) {
  for (std::int32_t w : weights_) {
    total_ += w;
    squares_ += static_cast<double>(w) * static_cast<double>(w);
  }
}

double SignatureView::distance(std::span<const TokenKey> sequence) const {
  if (total_ <= 0) return 1.0;
  const auto matched = static_cast<double>(matched_weight(keys_, weights_, sequence));
  if (measure_ == SignatureDistance::kOriginal) return 1.0 - matched / static_cast<double>(total_);
  if (sequence.empty()) return 1.0;
  // sqrt(Σw² · n) in one rounding: exact when the product is a perfect
  // square, so a sequence against a signature made from it alone gives
  // cosine exactly 1 (‖w‖ · sqrt(n) can miss by an ulp: distance 1e-16).
  const double cosine = matched / std::sqrt(squares_ * static_cast<double>(sequence.size()));
  return std::max(0.0, 1.0 - cosine);  // rounding can put a perfect match a hair below 0
}

Signature::Signature(SignatureOptions options) : options_(options) {}

void Signature::update(std::span<const TokenKey> sequence) {
  std::vector<std::uint32_t> row;
  if (options_.keep_rows) row.reserve(sequence.size());
  if (count_ == 0 || tokens_.empty()) {
    for (TokenKey t : sequence) {
      tokens_.push_back({t, 1, next_uid_});
      if (options_.keep_rows) row.push_back(next_uid_);
      ++next_uid_;
    }
  } else {
    std::vector<TokenKey> keys;
    std::vector<std::int32_t> weights;
    keys.reserve(tokens_.size());
    weights.reserve(tokens_.size());
    for (const Token& t : tokens_) {
      keys.push_back(t.key);
      weights.push_back(t.weight);
    }
    const Alignment al = align(keys, weights, sequence, options_.costs);
    std::vector<Token> merged;
    merged.reserve(tokens_.size() + sequence.size());
    if (options_.keep_rows) row.assign(sequence.size(), 0);
    for (const AlignStep& st : al.steps) {
      switch (st.op) {
        case AlignOp::kMatch: {
          Token t = tokens_[st.sig];
          ++t.weight;
          if (options_.keep_rows) row[st.seq] = t.uid;
          merged.push_back(t);
          break;
        }
        case AlignOp::kInsert:
          if (options_.keep_rows) row[st.seq] = next_uid_;
          merged.push_back({sequence[st.seq], 1, next_uid_++});
          break;
        case AlignOp::kDelete: merged.push_back(tokens_[st.sig]); break;
      }
    }
    tokens_ = std::move(merged);
  }
  ++count_;
  if (options_.keep_rows) rows_.push_back(std::move(row));
  if (options_.prune_every > 0 && count_ % options_.prune_every == 0) prune(options_.prune_weight);
}

void Signature::prune(std::int32_t min_weight) {
  std::erase_if(tokens_, [&](const Token& t) { return t.weight <= min_weight; });
}

SignatureView Signature::view() const { return view(options_.test_fraction); }

SignatureView Signature::view(double fraction) const {
  std::vector<TokenKey> keys;
  std::vector<std::int32_t> weights;
  const double need = fraction * count_;
  for (const Token& t : tokens_) {
    if (t.weight >= need - 1e-9) {
      keys.push_back(t.key);
      weights.push_back(t.weight);
    }
  }
  if (keys.empty()) {  // nothing survives: use the whole signature
    for (const Token& t : tokens_) {
      keys.push_back(t.key);
      weights.push_back(t.weight);
    }
  }
  return SignatureView(std::move(keys), std::move(weights), options_.distance);
}

bool operator==(const Signature::Token& a, const Signature::Token& b) {
  return a.key == b.key && a.weight == b.weight && a.uid == b.uid;
}

bool operator==(const Signature& a, const Signature& b) {
  return a.count_ == b.count_ && a.next_uid_ == b.next_uid_ && a.tokens_ == b.tokens_ &&
         a.rows_ == b.rows_;
}

nlohmann::json Signature::to_json(const SymbolTable& symbols) const {
  nlohmann::json tokens = nlohmann::json::array();
  for (const Token& t : tokens_) {
    const AllenToken a = AllenToken::from_key(t.key);
    tokens.push_back({{"p", symbols.name(a.first)},
                      {"rel", allen_name(a.rel)},
                      {"q", symbols.name(a.second)},
                      {"weight", t.weight},
                      {"uid", t.uid}});
  }
  return {{"format", "verbd.signature/1"},
          {"count", count_},
          {"next_uid", next_uid_},
          {"options",
           {{"match_bonus", options_.costs.match_bonus},
            {"skip_signature_per_weight", options_.costs.skip_signature_per_weight},
            {"skip_sequence", options_.costs.skip_sequence},
            {"prune_every", options_.prune_every},
            {"prune_weight", options_.prune_weight},
            {"test_fraction", options_.test_fraction},
            {"keep_rows", options_.keep_rows},
            {"distance", signature_distance_name(options_.distance)},
            {"contrast", options_.contrast}}},
          {"tokens", std::move(tokens)},
          {"rows", rows_}};
}

Result<Signature> Signature::from_json(const nlohmann::json& j, SymbolTable& symbols) {
  try {
    if (!j.is_object() || j.value("format", "") != "verbd.signature/1") {
      return Error{"expected an object with \"format\": \"verbd.signature/1\"", "format"};
    }
    SignatureOptions o;
    const auto& jo = j.at("options");
    o.costs.match_bonus = json_integer<std::int32_t>(jo.at("match_bonus"));
    o.costs.skip_signature_per_weight = json_integer<std::int32_t>(jo.at("skip_signature_per_weight"));
    o.costs.skip_sequence = json_integer<std::int32_t>(jo.at("skip_sequence"));
    o.prune_every = json_integer<std::int32_t>(jo.at("prune_every"));
    o.prune_weight = json_integer<std::int32_t>(jo.at("prune_weight"));
    o.test_fraction = jo.at("test_fraction").get<double>();
    o.keep_rows = jo.at("keep_rows").get<bool>();
    const auto measure = parse_signature_distance(jo.value("distance", "original"));
    if (!measure) return Error{"must be \"cosine\" or \"original\"", "options.distance"};
    o.distance = *measure;
    const auto contrast = jo.find("contrast");
    if (contrast != jo.end()) {
      if (!contrast->is_boolean()) return Error{"must be true or false", "options.contrast"};
      o.contrast = contrast->get<bool>();
    }
    if (!(o.test_fraction >= 0.0 && o.test_fraction <= 1.0)) {
      return Error{"must be a fraction in [0, 1]", "options.test_fraction"};
    }
    Signature s(o);
    s.count_ = json_integer<std::int32_t>(j.at("count"));
    s.next_uid_ = json_integer<std::uint32_t>(j.at("next_uid"));
    const auto& jt = j.at("tokens");
    for (std::size_t i = 0; i < jt.size(); ++i) {
      const auto& t = jt[i];
      auto rel = parse_allen(t.at("rel").get<std::string>());
      if (!rel) return Error{"unknown Allen relation", "tokens[" + std::to_string(i) + "].rel"};
      const AllenToken a{symbols.intern(t.at("p").get<std::string>()), *rel,
                         symbols.intern(t.at("q").get<std::string>())};
      const auto uid = json_integer<std::uint32_t>(t.at("uid"));
      if (uid >= s.next_uid_) {
        return Error{"uid not below next_uid", "tokens[" + std::to_string(i) + "].uid"};
      }
      const auto weight = json_integer<std::int32_t>(t.at("weight"));
      if (weight < 0) return Error{"must be >= 0", "tokens[" + std::to_string(i) + "].weight"};
      s.tokens_.push_back({a.key(), weight, uid});
    }
    if (s.count_ < 0) return Error{"must be >= 0", "count"};
    for (const auto& row : json_array(j.at("rows"))) {
      auto& r = s.rows_.emplace_back();
      for (const auto& uid : json_array(row)) r.push_back(json_integer<std::uint32_t>(uid));
    }
    for (std::size_t r = 0; r < s.rows_.size(); ++r) {
      for (std::uint32_t uid : s.rows_[r]) {
        if (uid >= s.next_uid_) return Error{"uid not below next_uid", "rows[" + std::to_string(r) + "]"};
      }
    }
    return s;
  } catch (const nlohmann::json::exception& e) {
    return Error{std::string("malformed signature JSON: ") + e.what(), ""};
  }
}

}  // namespace verbd
