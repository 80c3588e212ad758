// TokenCounts: how often each token occurs in some sequences, sorted by
// token. The work limits multiply two of them to bound, before anything is
// aligned, the match values an alignment or an LCS of those sequences will
// compute (alignment_matches in core/learn/alignment.h, for many sequences at
// once).
//
// A value; const member functions are safe to call from many threads.
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "core/qual/allen.h"

namespace verbd {

class TokenCounts {
 public:
  TokenCounts() = default;
  // The counts of the tokens of every sequence given.
  explicit TokenCounts(std::span<const std::span<const TokenKey>> sequences);
  explicit TokenCounts(std::span<const TokenKey> sequence);

  // Σ over tokens t of min(query(t), cap) · this(t), saturating: with cap
  // unbounded, the pairs of equal tokens between the query and these
  // sequences (the sparse alignment's matches); with cap the query's 64-bit
  // words, the column steps of the bit-parallel LCS (core/learn/lcs.h) of
  // these sequences against an index of the query.
  std::size_t matches(const TokenCounts& query, std::size_t cap = SIZE_MAX) const;

  std::size_t distinct() const { return counts_.size(); }

 private:
  std::vector<std::pair<TokenKey, std::size_t>> counts_;  // ascending by token
};

}  // namespace verbd
