#include "core/learn/lcs.h"

#include <bit>

namespace verbd {

LcsIndex::LcsIndex(std::span<const TokenKey> a) : length_(a.size()), words_((a.size() + 63) / 64) {
  for (std::size_t i = 0; i < a.size(); ++i) {
    entries_[a[i]].positions.push_back(static_cast<std::uint32_t>(i));
  }
  // A token whose occurrences outnumber an eighth of the words is cheaper to
  // keep as a dense vector than to set bit by bit per column. At most
  // 8·64 tokens qualify, so dense memory stays within 64 bytes per token of a.
  const std::size_t threshold = std::max<std::size_t>(1, words_ / 8);
  for (auto& [key, entry] : entries_) {
    if (words_ > 2 && entry.positions.size() < threshold) continue;
    entry.dense = static_cast<std::int32_t>(dense_.size() / words_);
    dense_.resize(dense_.size() + words_, 0);
    std::uint64_t* v = dense_.data() + static_cast<std::size_t>(entry.dense) * words_;
    for (std::uint32_t p : entry.positions) v[p / 64] |= std::uint64_t{1} << (p % 64);
    entry.positions.clear();
    entry.positions.shrink_to_fit();
  }
}

std::size_t LcsIndex::lcs(std::span<const TokenKey> b) const {
  if (length_ == 0 || b.empty()) return 0;
  std::vector<std::uint64_t> v(words_, ~std::uint64_t{0});
  std::vector<std::uint64_t> scratch(words_, 0);
  for (TokenKey t : b) {
    auto it = entries_.find(t);
    if (it == entries_.end()) continue;  // no match in a: the column leaves V unchanged
    const Entry& e = it->second;
    const std::uint64_t* m;
    if (e.dense >= 0) {
      m = dense_.data() + static_cast<std::size_t>(e.dense) * words_;
    } else {
      for (std::uint32_t p : e.positions) scratch[p / 64] |= std::uint64_t{1} << (p % 64);
      m = scratch.data();
    }
    // Hyyrö: V' = (V + (V & M)) | (V & ~M), with the carry across words.
    std::uint64_t carry = 0;
    for (std::size_t k = 0; k < words_; ++k) {
      const std::uint64_t vk = v[k], u = vk & m[k];
      const std::uint64_t t = vk + u;
      const std::uint64_t s = t + carry;
      carry = static_cast<std::uint64_t>(t < vk) | static_cast<std::uint64_t>(s < t);
      v[k] = s | (vk & ~m[k]);
    }
    if (e.dense < 0) {
      for (std::uint32_t p : e.positions) scratch[p / 64] = 0;
    }
  }
  std::size_t ones = 0;
  for (std::size_t k = 0; k < words_; ++k) {
    std::uint64_t word = v[k];
    if (k + 1 == words_ && length_ % 64) word |= ~std::uint64_t{0} << (length_ % 64);
    ones += static_cast<std::size_t>(std::popcount(word));
  }
  return words_ * 64 - ones;
}

std::size_t lcs_length(std::span<const TokenKey> a, std::span<const TokenKey> b) {
  return a.size() >= b.size() ? LcsIndex(a).lcs(b) : LcsIndex(b).lcs(a);
}

double lcs_distance(std::size_t lcs, std::size_t len_a, std::size_t len_b) {
  if (len_a + len_b == 0) return 0.0;
  return 1.0 - 2.0 * static_cast<double>(lcs) / static_cast<double>(len_a + len_b);
}

}  // namespace verbd
