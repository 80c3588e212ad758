// Dense ids for the distinct tokens of one sequence: an open-addressing hash
// table (linear probing, at most half full), so the alignment and LCS kernels
// map hundreds of thousands of tokens to small integers at a fraction of
// std::unordered_map's cost (no node per token).
//
// A value: not thread-safe while interned into; find() on a table no longer
// written may be called from any thread.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "core/qual/allen.h"

namespace verbd {

class TokenIds {
 public:
  static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

  // Room for `expected` distinct tokens without growing.
  explicit TokenIds(std::size_t expected = 0) { rebuild(expected); }

  // The id of t, a new one (the number of ids so far) when t is new.
  std::uint32_t intern(TokenKey t) {
    if (2 * (size_ + 1) > slots_.size()) rebuild(2 * size_ + 1);
    std::size_t h = slot(t);
    while (slots_[h].id != kNone) {
      if (slots_[h].key == t) return slots_[h].id;
      h = (h + 1) & mask_;
    }
    slots_[h] = {t, static_cast<std::uint32_t>(size_)};
    return static_cast<std::uint32_t>(size_++);
  }

  // The id of t, or kNone.
  std::uint32_t find(TokenKey t) const {
    for (std::size_t h = slot(t);; h = (h + 1) & mask_) {
      if (slots_[h].id == kNone || slots_[h].key == t) return slots_[h].id;
    }
  }

  // Starts loading t's slot into the cache: a loop over many tokens that
  // calls this a few tokens ahead of find() or intern() overlaps the cache
  // misses of a table larger than the cache. (Only a hint: no effect on
  // results.)
  void prefetch(TokenKey t) const { __builtin_prefetch(slots_.data() + slot(t)); }

  std::size_t size() const { return size_; }

 private:
  std::size_t slot(TokenKey t) const {
    return static_cast<std::size_t>((t * 0x9E3779B97F4A7C15ull) >> shift_);  // Fibonacci hashing
  }

  void rebuild(std::size_t expected) {
    unsigned bits = 4;
    while ((std::size_t{1} << bits) < 2 * expected) ++bits;
    std::vector<Slot> old(std::size_t{1} << bits);
    old.swap(slots_);
    mask_ = slots_.size() - 1;
    shift_ = 64 - bits;
    for (const Slot& e : old) {
      if (e.id == kNone) continue;
      std::size_t k = slot(e.key);
      while (slots_[k].id != kNone) k = (k + 1) & mask_;
      slots_[k] = e;
    }
  }

  // Key and id side by side: a probe touches one cache line.
  struct Slot {
    TokenKey key = 0;
    std::uint32_t id = kNone;
  };
  std::vector<Slot> slots_;
  std::size_t mask_ = 0;
  unsigned shift_ = 64;
  std::size_t size_ = 0;
};

}  // namespace verbd
