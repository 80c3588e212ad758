#include "core/learn/token_counts.h"

#include <algorithm>
#include <limits>

namespace verbd {

namespace {

std::vector<std::pair<TokenKey, std::size_t>> run_lengths(std::vector<TokenKey> tokens) {
  std::sort(tokens.begin(), tokens.end());
  std::vector<std::pair<TokenKey, std::size_t>> out;
  for (TokenKey t : tokens) {
    if (out.empty() || out.back().first != t) out.emplace_back(t, 0);
    ++out.back().second;
  }
  return out;
}

}  // namespace

TokenCounts::TokenCounts(std::span<const std::span<const TokenKey>> sequences) {
  std::vector<TokenKey> all;
  std::size_t n = 0;
  for (const auto& s : sequences) n += s.size();
  all.reserve(n);
  for (const auto& s : sequences) all.insert(all.end(), s.begin(), s.end());
  counts_ = run_lengths(std::move(all));
}

TokenCounts::TokenCounts(std::span<const TokenKey> sequence)
    : counts_(run_lengths(std::vector<TokenKey>(sequence.begin(), sequence.end()))) {}

std::size_t TokenCounts::matches(const TokenCounts& query, std::size_t cap) const {
  constexpr std::size_t kMax = std::numeric_limits<std::size_t>::max();
  std::size_t total = 0;
  auto it = counts_.begin();
  for (const auto& [t, q] : query.counts_) {
    it = std::lower_bound(it, counts_.end(), t, [](const auto& c, TokenKey k) { return c.first < k; });
    if (it == counts_.end()) break;
    if (it->first != t) continue;
    const std::size_t a = std::min(q, cap);
    if (it->second != 0 && a > (kMax - total) / it->second) return kMax;
    total += a * it->second;
  }
  return total;
}

}  // namespace verbd
