#include "core/learn/signature.h"

#include <algorithm>
#include <cmath>
#include <limits>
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
  (void)update_within(sequence, std::numeric_limits<std::size_t>::max());
}

bool Signature::update_within(std::span<const TokenKey> sequence, std::size_t max_matches) {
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
    const std::optional<Alignment> aligned = align_within(keys, weights, sequence, options_.costs, max_matches);
    if (!aligned) return false;
    const Alignment& al = *aligned;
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
  return true;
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

namespace {

// The members of a signature's JSON that a long signature makes long: read
// one element at a time (from_json_text), never held as a document.
constexpr std::string_view kTokens = "tokens";
constexpr std::string_view kRows = "rows";

// An error found while the text is still being parsed: it stops the parse.
struct Stop {
  Error error;
};

}  // namespace

std::string Signature::to_json_text(const SymbolTable& symbols) const {
  // The head is small; the tokens and rows are written by hand, as
  // nlohmann's dump() would (members in key order), so that a signature of
  // millions of tokens costs its text and not a document several times larger.
  const nlohmann::json head{{"format", "verbd.signature/1"},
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
                              {"contrast", options_.contrast}}}};
  std::string out = head.dump();
  out.pop_back();  // its closing brace: "rows" and "tokens" sort after every key of the head
  std::vector<std::string> quoted(symbols.size());  // a proposition's name as a JSON string, once each
  auto name = [&](PropId p) -> const std::string& {
    if (quoted[p].empty()) quoted[p] = nlohmann::json(symbols.name(p)).dump();
    return quoted[p];
  };
  // Reserved at once from a bound on the text (a few digits and a relation
  // name a token), not grown by doubling through twice its size.
  std::size_t bound = out.size() + 32;
  for (const Token& t : tokens_) {
    const AllenToken a = AllenToken::from_key(t.key);
    bound += name(a.first).size() + name(a.second).size() + 72;
  }
  for (const auto& row : rows_) bound += 2 + row.size() * 11;
  out.reserve(bound);
  out += ",\"rows\":[";
  for (std::size_t r = 0; r < rows_.size(); ++r) {
    if (r > 0) out += ',';
    out += '[';
    for (std::size_t i = 0; i < rows_[r].size(); ++i) {
      if (i > 0) out += ',';
      out += std::to_string(rows_[r][i]);
    }
    out += ']';
  }
  out += "],\"tokens\":[";
  for (std::size_t i = 0; i < tokens_.size(); ++i) {
    const Token& t = tokens_[i];
    const AllenToken a = AllenToken::from_key(t.key);
    if (i > 0) out += ',';
    out += "{\"p\":";
    out += name(a.first);
    out += ",\"q\":";
    out += name(a.second);
    out += ",\"rel\":\"";
    out += allen_name(a.rel);
    out += "\",\"uid\":";
    out += std::to_string(t.uid);
    out += ",\"weight\":";
    out += std::to_string(t.weight);
    out += '}';
  }
  out += "]}";
  return out;
}

nlohmann::json Signature::to_json(const SymbolTable& symbols) const {
  return nlohmann::json::parse(to_json_text(symbols));
}

Result<Signature> Signature::from_json(const nlohmann::json& j, SymbolTable& symbols) {
  return from_json_text(j.dump(), symbols);
}

Result<Signature> Signature::from_json_text(std::string_view text, SymbolTable& symbols) {
  std::vector<Token> tokens;
  std::vector<std::vector<std::uint32_t>> rows;
  try {
    // The parse keeps the small members as a document and hands each element
    // of "tokens" and "rows" to the code below as it completes, then drops it.
    std::string top_key;           // the root member being parsed
    std::string_view streaming;    // kTokens or kRows while inside that array
    std::size_t element = 0;       // index of the next element of it
    bool seen_tokens = false, seen_rows = false;
    auto read_token = [&](const nlohmann::json& t, std::size_t i) {
      const std::string at = "tokens[" + std::to_string(i) + "]";
      if (!t.is_object()) throw nlohmann::json::type_error::create(302, at + " must be an object", &t);
      auto rel = parse_allen(t.at("rel").get<std::string>());
      if (!rel) throw Stop{Error{"unknown Allen relation", at + ".rel"}};
      const AllenToken a{symbols.intern(t.at("p").get<std::string>()), *rel,
                         symbols.intern(t.at("q").get<std::string>())};
      const auto uid = json_integer<std::uint32_t>(t.at("uid"));
      const auto weight = json_integer<std::int32_t>(t.at("weight"));
      if (weight < 0) throw Stop{Error{"must be >= 0", at + ".weight"}};
      tokens.push_back({a.key(), weight, uid});
    };
    auto read_row = [&](const nlohmann::json& row) {
      auto& r = rows.emplace_back();
      for (const auto& uid : json_array(row)) r.push_back(json_integer<std::uint32_t>(uid));
    };
    const nlohmann::json j = nlohmann::json::parse(
        text, [&](int depth, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
          using E = nlohmann::json::parse_event_t;
          if (depth == 1 && event == E::key) {
            top_key = parsed.get<std::string>();
          } else if (depth == 1 && event == E::array_start && (top_key == kTokens || top_key == kRows)) {
            bool& seen = top_key == kTokens ? seen_tokens : seen_rows;
            if (seen) throw Stop{Error{"given twice", top_key}};
            seen = true;
            streaming = top_key == kTokens ? kTokens : kRows;
            element = 0;
          } else if (depth == 1 && event == E::array_end) {
            streaming = {};
          } else if (depth == 2 && !streaming.empty() &&
                     (event == E::object_end || event == E::array_end || event == E::value)) {
            if (streaming == kTokens) read_token(parsed, element++);
            else read_row(parsed);
            return false;
          }
          return true;
        });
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
    // "tokens" and "rows" were read above; what is left of them here is
    // either nothing or a value that is not an array.
    json_array(j.at("tokens"));
    json_array(j.at("rows"));
    Signature s(o);
    s.count_ = json_integer<std::int32_t>(j.at("count"));
    s.next_uid_ = json_integer<std::uint32_t>(j.at("next_uid"));
    if (s.count_ < 0) return Error{"must be >= 0", "count"};
    for (std::size_t i = 0; i < tokens.size(); ++i) {
      if (tokens[i].uid >= s.next_uid_) {
        return Error{"uid not below next_uid", "tokens[" + std::to_string(i) + "].uid"};
      }
    }
    for (std::size_t r = 0; r < rows.size(); ++r) {
      for (std::uint32_t uid : rows[r]) {
        if (uid >= s.next_uid_) return Error{"uid not below next_uid", "rows[" + std::to_string(r) + "]"};
      }
    }
    s.tokens_ = std::move(tokens);
    s.rows_ = std::move(rows);
    return s;
  } catch (const Stop& stop) {
    return stop.error;
  } catch (const nlohmann::json::exception& e) {
    return Error{std::string("malformed signature JSON: ") + e.what(), ""};
  }
}

}  // namespace verbd
