#include "core/learn/lcs.h"

#include <algorithm>
#include <bit>

namespace verbd {

LcsIndex::LcsIndex(std::span<const TokenKey> a)
    : length_(a.size()), words_((a.size() + 63) / 64), ids_(a.size()) {
  std::vector<std::uint32_t> id(a.size());
  constexpr std::size_t kAhead = 8;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (i + kAhead < a.size()) ids_.prefetch(a[i + kAhead]);
    id[i] = ids_.intern(a[i]);
  }
  start_.assign(ids_.size() + 1, 0);
  for (std::uint32_t x : id) ++start_[x + 1];
  for (std::size_t x = 1; x < start_.size(); ++x) start_[x] += start_[x - 1];
  pos_.resize(a.size());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < a.size(); ++i) pos_[fill[id[i]]++] = static_cast<std::uint32_t>(i);
  // A token whose occurrences outnumber an eighth of the words is cheaper to
  // keep as a dense vector than to visit position by position per column. At
  // most 8·64 tokens qualify, so dense memory stays within 64 bytes per token
  // of a.
  const std::size_t threshold = std::max<std::size_t>(1, words_ / 8);
  dense_of_.assign(ids_.size(), -1);
  for (std::size_t x = 0; x < ids_.size(); ++x) {
    if (words_ > 2 && start_[x + 1] - start_[x] < threshold) continue;
    dense_of_[x] = static_cast<std::int32_t>(dense_.size() / words_);
    dense_.resize(dense_.size() + words_, 0);
    std::uint64_t* v = dense_.data() + static_cast<std::size_t>(dense_of_[x]) * words_;
    for (std::uint32_t k = start_[x]; k < start_[x + 1]; ++k) {
      v[pos_[k] / 64] |= std::uint64_t{1} << (pos_[k] % 64);
    }
  }
}

namespace {

constexpr std::uint64_t kOnes = ~std::uint64_t{0};

// The bit vector V of the recurrence and, one bit per word, which of its
// words are not all ones: a carry passes through all-ones words unchanged, so
// it jumps to the next marked one.
struct Recurrence {
  std::vector<std::uint64_t> v;
  std::vector<std::uint64_t> marked;

  explicit Recurrence(std::size_t words) : v(words, kOnes), marked((words + 63) / 64, 0) {}

  void set(std::size_t k, std::uint64_t x) {
    v[k] = x;
    const std::uint64_t bit = std::uint64_t{1} << (k % 64);
    marked[k / 64] = x == kOnes ? marked[k / 64] & ~bit : marked[k / 64] | bit;
  }

  // The first word in [k, end) that is not all ones, or end.
  std::size_t next_marked(std::size_t k, std::size_t end) const {
    if (k >= end) return end;
    std::size_t g = k / 64;
    std::uint64_t bits = marked[g] & (kOnes << (k % 64));
    while (bits == 0) {
      if (++g * 64 >= end) return end;
      bits = marked[g];
    }
    return std::min(end, g * 64 + static_cast<std::size_t>(std::countr_zero(bits)));
  }

  // One column of Hyyrö's recurrence, V' = (V + (V & M)) | (V & ~M), with
  // the carry across words, for a dense match vector m.
  void dense(const std::uint64_t* m) {
    std::uint64_t carry = 0;
    for (std::size_t k = 0; k < v.size(); ++k) {
      const std::uint64_t vk = v[k], u = vk & m[k];
      const std::uint64_t t = vk + u;
      const std::uint64_t s = t + carry;
      carry = static_cast<std::uint64_t>(t < vk) | static_cast<std::uint64_t>(s < t);
      v[k] = s | (vk & ~m[k]);
    }
    std::fill(marked.begin(), marked.end(), 0);
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (v[k] != kOnes) marked[k / 64] |= std::uint64_t{1} << (k % 64);
    }
  }

  // Carries 1 into words [k, end): an all-ones word stays so and passes it
  // on; the first other word absorbs it, V' = (V + 1) | V. Returns the carry
  // out.
  std::uint64_t carry_through(std::size_t k, std::size_t end) {
    k = next_marked(k, end);
    if (k == end) return 1;
    set(k, (v[k] + 1) | v[k]);
    return 0;
  }

  // The same column for a token at a few ascending positions: M is zero in
  // every other word, where V' = V without a carry in, so only the
  // positions' words and a carry's landing word are visited.
  void sparse(std::span<const std::uint32_t> positions) {
    std::uint64_t carry = 0;
    std::size_t next = 0;  // the first word not visited yet
    for (std::size_t p = 0; p < positions.size();) {
      const std::size_t w = positions[p] / 64;
      std::uint64_t mk = 0;
      for (; p < positions.size() && positions[p] / 64 == w; ++p) {
        mk |= std::uint64_t{1} << (positions[p] % 64);
      }
      if (carry != 0) carry = carry_through(next, w);
      const std::uint64_t vk = v[w], u = vk & mk;
      const std::uint64_t t = vk + u;
      const std::uint64_t s = t + carry;
      carry = static_cast<std::uint64_t>(t < vk) | static_cast<std::uint64_t>(s < t);
      set(w, s | (vk & ~mk));
      next = w + 1;
    }
    if (carry != 0) carry_through(next, v.size());
  }
};

}  // namespace

std::size_t LcsIndex::lcs(std::span<const TokenKey> b) const {
  if (length_ == 0 || b.empty()) return 0;
  Recurrence c(words_);
  constexpr std::size_t kAhead = 8;  // tokens whose slots are fetched ahead (token_ids.h)
  for (std::size_t j = 0; j < b.size(); ++j) {
    if (j + kAhead < b.size()) ids_.prefetch(b[j + kAhead]);
    const std::uint32_t x = ids_.find(b[j]);
    if (x == TokenIds::kNone) continue;  // no match in a: the column leaves V unchanged
    if (dense_of_[x] >= 0) {
      c.dense(dense_.data() + static_cast<std::size_t>(dense_of_[x]) * words_);
    } else {
      c.sparse({pos_.data() + start_[x], start_[x + 1] - start_[x]});
    }
  }
  const std::vector<std::uint64_t>& v = c.v;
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
