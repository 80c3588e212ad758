// Longest common subsequence of two token sequences, bit-parallel
// (Allison–Dix / Hyyrö): 64 DP cells per machine word, over the token
// alphabet. Memory is linear in the sequence lengths: tokens that occur often
// in the indexed sequence get a dense match vector; a rare one updates only
// the words holding its positions and the word where its carry lands
// (elsewhere its match vector is zero and a word does not change; a carry
// passes all-ones words unchanged, found by a bitmap of the others), so its
// column costs about its occurrences, not the sequence length.
//
// LcsIndex is immutable after construction and safe to share between threads;
// each lcs() call uses its own scratch memory.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/learn/token_ids.h"
#include "core/qual/allen.h"

namespace verbd {

class LcsIndex {
 public:
  explicit LcsIndex(std::span<const TokenKey> a);

  std::size_t size() const { return length_; }
  // The LCS length of the indexed sequence and `b`.
  std::size_t lcs(std::span<const TokenKey> b) const;

 private:
  std::size_t length_ = 0;
  std::size_t words_ = 0;
  TokenIds ids_;                        // the distinct tokens of a
  std::vector<std::uint32_t> start_;    // token id → its positions pos_[start_[id], start_[id+1])
  std::vector<std::uint32_t> pos_;      // positions in a, ascending per token
  std::vector<std::int32_t> dense_of_;  // token id → index of its dense vector, or -1
  std::vector<std::uint64_t> dense_;    // dense match vectors, words_ each
};

// One-shot convenience: indexes the longer of the two.
std::size_t lcs_length(std::span<const TokenKey> a, std::span<const TokenKey> b);

// The k-NN distance 1 - 2·LCS/(|a|+|b|); 0 when both are empty.
double lcs_distance(std::size_t lcs, std::size_t len_a, std::size_t len_b);

}  // namespace verbd
