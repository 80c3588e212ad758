// Weighted global alignment (Needleman–Wunsch) of a signature — tokens with
// integer weights — against a plain token sequence (every token weight 1).
//
// Scoring (maximised): aligning equal tokens scores the sum of their weights
// (signature weight + `match_bonus`, the sequence token's weight); unequal
// tokens are never aligned; skipping a signature token costs its weight times
// `skip_signature_per_weight`; inserting a sequence token the signature lacks
// costs `skip_sequence` (free by default).
//
// Tie-breaking is deterministic: tracing back from the end, a match is taken
// when it is optimal, else an insertion (sequence token unaligned), else a
// deletion (signature token skipped). With skip_sequence 0 and every match
// gain positive (weight + match_bonus + weight × skip_signature_per_weight >
// 0, as with the default costs) the alignment follows that rule
// exactly at every size, from the values of the matching pairs alone (time
// O(matches · log(sequence length)) plus one pass over both sides, memory
// linear in the matches or, past a budget, about 2·sqrt(matches × sequence
// length)). Otherwise alignments of
// up to kFullMatrixCells cells are traced on the full matrix and larger ones
// use Hirschberg's divide-and-conquer in linear memory, which yields an
// alignment of the same optimal score (ties within each block broken as
// above).
//
// Score-only functions need memory linear in the sequence length (with
// skip_sequence 0, time O(matches · log(sequence length)) as above).
// All functions are pure and thread-safe.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "core/qual/allen.h"

namespace verbd {

struct AlignmentCosts {
  std::int32_t match_bonus = 1;                // the sequence token's own weight
  std::int32_t skip_signature_per_weight = 1;  // cost of skipping a signature token, per weight
  std::int32_t skip_sequence = 0;              // cost of inserting a new sequence token
  friend bool operator==(const AlignmentCosts&, const AlignmentCosts&) = default;
};

enum class AlignOp : std::uint8_t {
  kMatch,   // signature token sig and sequence token seq are aligned
  kInsert,  // sequence token seq has no partner (a new token for the signature)
  kDelete,  // signature token sig has no partner
};

struct AlignStep {
  AlignOp op;
  std::uint32_t sig;  // index into the signature (kMatch, kDelete)
  std::uint32_t seq;  // index into the sequence (kMatch, kInsert)
};

struct Alignment {
  std::int64_t score = 0;
  std::vector<AlignStep> steps;  // in order, first token first
};

inline constexpr std::size_t kFullMatrixCells = std::size_t{1} << 24;

// The optimal alignment with its steps. `weights` has one entry per signature
// token, each >= 0.
Alignment align(std::span<const TokenKey> signature, std::span<const std::int32_t> weights,
                std::span<const TokenKey> sequence, const AlignmentCosts& costs = {});

// The pairs (i, j) with signature[i] == sequence[j], saturating: the matches
// whose values the sparse form of align() and matched_weight() computes, the
// work they do beyond a pass over both sides (each match costs a
// log(sequence length) step, ~10 ns). Linear time. The work limits compare
// it before aligning (api/limits.h).
std::size_t alignment_matches(std::span<const TokenKey> signature, std::span<const TokenKey> sequence);

// align(), unless alignment_matches() is past `max_matches`: then nullopt,
// found from align()'s own encoding before any match is computed.
std::optional<Alignment> align_within(std::span<const TokenKey> signature, std::span<const std::int32_t> weights,
                                      std::span<const TokenKey> sequence, const AlignmentCosts& costs,
                                      std::size_t max_matches);

namespace detail {
// align() with `chain_budget` match values held at once by the exact
// traceback (align() uses 2^24); tests force its block-by-block form with a
// small budget.
Alignment align_with_chain_budget(std::span<const TokenKey> signature,
                                  std::span<const std::int32_t> weights,
                                  std::span<const TokenKey> sequence, const AlignmentCosts& costs,
                                  std::size_t chain_budget);
}  // namespace detail

// The optimal score only, in linear memory.
std::int64_t alignment_score(std::span<const TokenKey> signature,
                             std::span<const std::int32_t> weights,
                             std::span<const TokenKey> sequence, const AlignmentCosts& costs = {});

// The largest total signature weight that an order-preserving matching of
// signature tokens to equal sequence tokens can reach (a weighted LCS; gaps
// free on both sides). The numerator of the signature distance.
std::int64_t matched_weight(std::span<const TokenKey> signature,
                            std::span<const std::int32_t> weights,
                            std::span<const TokenKey> sequence);

}  // namespace verbd
