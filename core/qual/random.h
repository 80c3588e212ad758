// The one source of seeded randomness in verbd. Every random choice takes a
// seed, and the same seed gives the same numbers on every platform and
// standard library: the engines' raw output is fully specified, and the
// distributions (bounded integers, doubles, shuffles) are drawn here rather
// than with <random>'s, whose algorithms the standard leaves open.
//
// Two engines, one drawing code (BasicRng):
//  - Rng (std::mt19937_64): planners (UCT), scenario orders, synthetic data;
//  - SplitMixRng (SplitMix64): the scenario generator, seeded per scenario so
//    that scenario i of a stream depends only on (seed, i).
// Which engine a caller uses is part of its output: changing it would change
// every generated scenario or planned action for a seed.
//
// An Rng is a plain value, not thread-safe: give each thread its own.
#pragma once

#include <cstdint>
#include <random>
#include <utility>
#include <vector>

namespace verbd {

// SplitMix64's output function: a bijective mix of 64 bits, also good for
// deriving independent seeds from (seed, index) pairs.
constexpr std::uint64_t splitmix64_mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// SplitMix64 (Steele, Lea, Flood): a tiny, fully specified 64-bit engine;
// a UniformRandomBitGenerator.
class SplitMix64 {
 public:
  using result_type = std::uint64_t;
  static constexpr std::uint64_t kGamma = 0x9E3779B97F4A7C15ull;
  explicit SplitMix64(std::uint64_t seed) : s_(seed) {}
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return ~result_type{0}; }
  result_type operator()() { return splitmix64_mix(s_ += kGamma); }

 private:
  std::uint64_t s_;
};

template <typename Engine>
class BasicRng {
 public:
  explicit BasicRng(std::uint64_t seed) : engine_(seed) {}

  std::uint64_t next() { return engine_(); }
  // Uniform in [0, n), n > 0, without modulo bias.
  std::uint64_t below(std::uint64_t n) {
    const std::uint64_t limit = ~std::uint64_t{0} - (~std::uint64_t{0} % n);
    std::uint64_t x;
    do x = engine_();
    while (x >= limit);
    return x % n;
  }
  // Uniform integer in [lo, hi].
  std::int64_t between(std::int64_t lo, std::int64_t hi) {
    return lo + static_cast<std::int64_t>(below(static_cast<std::uint64_t>(hi - lo) + 1));
  }
  // Uniform in [0, 1), from the top 53 bits of one draw.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  // Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

  template <typename T>
  void shuffle(std::vector<T>& v) {  // Fisher–Yates
    for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[below(i)]);
  }

 private:
  Engine engine_;
};

using Rng = BasicRng<std::mt19937_64>;
using SplitMixRng = BasicRng<SplitMix64>;

}  // namespace verbd
