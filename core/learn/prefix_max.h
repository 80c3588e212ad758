// Prefix maxima of values raised at columns [0, m): below(c) is the largest
// value raised at a column < c, or 0. The sparse alignment kernels
// (alignment.cpp) ask one below() and one raise() per matching pair.
//
// Kept as a staircase: the columns where below(c + 1) steps up ("steps",
// values strictly increasing left to right, all > 0), in a bitset with a
// 64-ary summary tree, the value of each step beside it. below(c) is the
// value of the nearest step left of c; raise(c, v) adds a step at c when v
// is above below(c + 1) and removes the steps right of c it covers (each
// step is removed at most once). For m = 556 577 the bitset is 70 KB and
// fits the cache, where a Fenwick tree over the columns touches about
// log2(m) scattered words of a 2 MB array per call; the values are the
// same (tests/learn/prefix_max_test.cpp).
//
// A value; not thread-safe while raised.
#pragma once

#include <bit>
#include <cstdint>
#include <utility>
#include <vector>

namespace verbd {

template <typename S>
class PrefixMax {
 public:
  // A step: its column and value.
  using Step = std::pair<std::uint32_t, S>;
  using Steps = std::vector<Step>;

  explicit PrefixMax(std::size_t m) : value_(m) {
    std::size_t n = m;
    do {
      n = (n + 63) / 64;
      bits_.emplace_back(n, 0);
    } while (n > 1);
  }

  // The largest value raised at columns [0, c), or 0.
  S below(std::size_t c) const {
    if (c == 0) return S{0};
    const std::size_t x = last_at_most(c - 1);
    return x == kNone ? S{0} : value_[x];
  }

  // Records value v at column c.
  void raise(std::size_t c, S v) { raise_over(c, v, below(c + 1)); }

  // A match at column c of gain s: v = below(c) + s, recorded at c; returns
  // v. (One search where below() and raise() take two.)
  S extend(std::size_t c, S s) {
    const S before = below(c);
    const S v = before + s;
    raise_over(c, v, is_step(c) ? value_[c] : before);
    return v;
  }

  // Starts loading what below(c) and raise(c, ·) read near column c (a
  // hint; no effect on results).
  void prefetch(std::size_t c) const {
    __builtin_prefetch(bits_[0].data() + c / 64);
    __builtin_prefetch(value_.data() + c);
  }

  // The steps, left to right: the whole state, for restore().
  Steps steps() const {
    Steps out;
    const std::vector<std::uint64_t>& b = bits_[0];
    for (std::size_t w = 0; w < b.size(); ++w) {
      for (std::uint64_t word = b[w]; word != 0; word &= word - 1) {
        const std::size_t x = w * 64 + static_cast<std::size_t>(std::countr_zero(word));
        out.push_back({static_cast<std::uint32_t>(x), value_[x]});
      }
    }
    return out;
  }

  // Back to the state whose steps() these are (none: nothing raised).
  void restore(const Steps& steps) {
    for (auto& level : bits_) std::fill(level.begin(), level.end(), 0);
    for (const auto& [x, v] : steps) {
      set(x);
      value_[x] = v;
    }
  }

 private:
  static constexpr std::size_t kNone = ~std::size_t{0};

  bool is_step(std::size_t x) const { return (bits_[0][x / 64] >> (x % 64)) & 1; }

  // raise(c, v) when below(c + 1) == at.
  void raise_over(std::size_t c, S v, S at) {
    if (v <= at) return;
    set(c);
    value_[c] = v;
    for (std::size_t x = first_at_least(c + 1); x != kNone && value_[x] <= v;
         x = first_at_least(x + 1)) {
      clear(x);
    }
  }

  // The largest step column <= x, or kNone.
  std::size_t last_at_most(std::size_t x) const {
    std::size_t l = 0;
    for (;;) {
      const std::size_t w = x / 64;
      const std::uint64_t word = bits_[l][w] & (~std::uint64_t{0} >> (63 - x % 64));
      if (word != 0) {
        x = w * 64 + 63 - static_cast<std::size_t>(std::countl_zero(word));
        while (l-- > 0) x = x * 64 + 63 - static_cast<std::size_t>(std::countl_zero(bits_[l][x]));
        return x;
      }
      if (w == 0 || ++l == bits_.size()) return kNone;
      x = w - 1;
    }
  }

  // The smallest step column >= x, or kNone.
  std::size_t first_at_least(std::size_t x) const {
    std::size_t l = 0;
    for (;;) {
      const std::size_t w = x / 64;
      if (w >= bits_[l].size()) return kNone;
      const std::uint64_t word = bits_[l][w] & (~std::uint64_t{0} << (x % 64));
      if (word != 0) {
        x = w * 64 + static_cast<std::size_t>(std::countr_zero(word));
        while (l-- > 0) x = x * 64 + static_cast<std::size_t>(std::countr_zero(bits_[l][x]));
        return x;
      }
      if (++l == bits_.size()) return kNone;
      x = w + 1;
    }
  }

  void set(std::size_t x) {
    for (auto& level : bits_) {
      std::uint64_t& word = level[x / 64];
      const bool had = word != 0;
      word |= std::uint64_t{1} << (x % 64);
      if (had) return;  // the levels above already mark this word
      x /= 64;
    }
  }

  void clear(std::size_t x) {
    for (auto& level : bits_) {
      std::uint64_t& word = level[x / 64];
      word &= ~(std::uint64_t{1} << (x % 64));
      if (word != 0) return;
      x /= 64;
    }
  }

  std::vector<std::vector<std::uint64_t>> bits_;  // bits_[0]: the step columns; bits_[l+1]: non-zero words of bits_[l]
  std::vector<S> value_;                          // the value of each step (garbage elsewhere)
};

}  // namespace verbd
