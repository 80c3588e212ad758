// Signature: the weighted qualitative sequence of a verb or class (Kerr's
// CAVE). Trained by aligning each new sequence with the signature
// (alignment.h): aligned tokens gain +1, unaligned new tokens are inserted
// with weight 1 at their aligned place, unaligned signature tokens stay.
// Tokens whose weight stays low are pruned periodically; at test time only
// tokens seen in at least a fraction of the training sequences are used.
//
// Every token has a stable uid, and the signature keeps, for each training
// sequence, its aligned row: for each of the sequence's tokens the uid of the
// signature token it was aligned with or inserted as (the Verb FSM learner
// needs these). A uid in a row may name a token that was pruned since.
//
// A Signature is a value: not thread-safe while updated; a SignatureView
// (the test-time form) is immutable and may be shared between threads.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/learn/alignment.h"
#include "core/qual/result.h"
#include "core/qual/symbol_table.h"

namespace verbd {

// How a test-time signature measures a sequence. With m the largest total
// weight of signature tokens matched in order by the sequence (a weighted
// LCS):
//   kOriginal  1 − m / Σw                      (Kerr's CAVE)
//   kCosine    1 − m / (‖w‖₂ · sqrt(|sequence|))
// kCosine is the cosine between the signature's weight vector and the
// sequence's 0/1 vector restricted to the aligned tokens; it is in [0, 1]
// (Cauchy–Schwarz) and 0 for a sequence against a signature made from it
// alone. It does not let a few heavy tokens decide alone, which on Kerr's
// data separates left from right and the handwriting letters better (see
// README, "Classification results").
enum class SignatureDistance : std::uint8_t { kOriginal, kCosine };

std::string_view signature_distance_name(SignatureDistance d);  // "original", "cosine"
std::optional<SignatureDistance> parse_signature_distance(std::string_view name);

struct SignatureOptions {
  AlignmentCosts costs;
  // Periodic pruning: after every `prune_every`-th training sequence, drop the
  // tokens of weight <= prune_weight (0 = never prune during training).
  std::int32_t prune_every = 10;
  std::int32_t prune_weight = 3;
  // Test-time pruning: keep the tokens with weight >= test_fraction × count
  // (a fraction in [0,1]; if none survives, the whole signature is used).
  double test_fraction = 0.5;
  // Keep each training sequence's aligned row.
  bool keep_rows = true;
  SignatureDistance distance = SignatureDistance::kCosine;
  // Test-time: weigh each class's tokens against the competing classes'
  // (contrast.h) before measuring.
  bool contrast = false;
  friend bool operator==(const SignatureOptions&, const SignatureOptions&) = default;
};

// The immutable test-time form of a signature.
class SignatureView {
 public:
  SignatureView() = default;
  SignatureView(std::vector<TokenKey> keys, std::vector<std::int32_t> weights,
                SignatureDistance measure = SignatureDistance::kCosine);

  // The distance of `sequence` as `measure` says, in [0, 1]; 1 for an empty
  // view or an empty sequence.
  double distance(std::span<const TokenKey> sequence) const;
  std::size_t size() const { return keys_.size(); }
  std::int64_t total_weight() const { return total_; }
  const std::vector<TokenKey>& keys() const { return keys_; }
  const std::vector<std::int32_t>& weights() const { return weights_; }
  SignatureDistance measure() const { return measure_; }

 private:
  std::vector<TokenKey> keys_;
  std::vector<std::int32_t> weights_;
  std::int64_t total_ = 0;
  double squares_ = 0;  // Σw², for the cosine's ‖w‖₂
  SignatureDistance measure_ = SignatureDistance::kCosine;
};

class Signature {
 public:
  struct Token {
    TokenKey key = 0;
    std::int32_t weight = 0;
    std::uint32_t uid = 0;
  };

  explicit Signature(SignatureOptions options = {});

  // Adds one training sequence (the first one creates the signature with all
  // weights 1). Applies periodic pruning as the options say.
  void update(std::span<const TokenKey> sequence);
  // update(), unless aligning the sequence would compute more than
  // `max_matches` match values (alignment_matches): then the signature is
  // left as it was and false returned. (The first sequence is not aligned.)
  bool update_within(std::span<const TokenKey> sequence, std::size_t max_matches);
  // Drops every token with weight <= min_weight.
  void prune(std::int32_t min_weight);

  std::int32_t count() const { return count_; }
  const std::vector<Token>& tokens() const { return tokens_; }
  const std::vector<std::vector<std::uint32_t>>& rows() const { return rows_; }
  const SignatureOptions& options() const { return options_; }

  // The test-time view (pruned to options().test_fraction).
  SignatureView view() const;
  SignatureView view(double fraction) const;
  double distance(std::span<const TokenKey> sequence) const { return view().distance(sequence); }

  // JSON with token names, so a model can be stored and read back into
  // another symbol table: {"format":"verbd.signature/1", "count", "options",
  // "next_uid", "tokens":[{"p","rel","q","weight","uid"}], "rows":[[uid…]…]}.
  // The text form is what the store keeps: written and read one token at a
  // time, so that a signature of millions of tokens costs about its text's
  // size (~75 bytes a token) and not a document several times that. The
  // nlohmann forms go through the text.
  std::string to_json_text(const SymbolTable& symbols) const;
  static Result<Signature> from_json_text(std::string_view text, SymbolTable& symbols);
  nlohmann::json to_json(const SymbolTable& symbols) const;
  static Result<Signature> from_json(const nlohmann::json& j, SymbolTable& symbols);

  friend bool operator==(const Signature& a, const Signature& b);

 private:
  SignatureOptions options_;
  std::vector<Token> tokens_;
  std::vector<std::vector<std::uint32_t>> rows_;
  std::int32_t count_ = 0;
  std::uint32_t next_uid_ = 0;
};

bool operator==(const Signature::Token& a, const Signature::Token& b);

}  // namespace verbd
