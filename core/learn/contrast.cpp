#include "core/learn/contrast.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace verbd {

std::vector<SignatureView> contrast_views(const std::vector<SignatureView>& views,
                                          const std::vector<std::int32_t>& counts) {
  const std::size_t n = views.size();
  // share[c][k] = f_c(k).
  std::vector<std::unordered_map<TokenKey, double>> share(n);
  for (std::size_t c = 0; c < n; ++c) {
    const double count = counts[c] > 0 ? static_cast<double>(counts[c]) : 1.0;
    const auto& keys = views[c].keys();
    const auto& weights = views[c].weights();
    for (std::size_t i = 0; i < keys.size(); ++i) share[c][keys[i]] += weights[i] / count;
  }
  std::vector<SignatureView> out;
  out.reserve(n);
  for (std::size_t c = 0; c < n; ++c) {
    const auto& keys = views[c].keys();
    const auto& weights = views[c].weights();
    std::vector<TokenKey> k2;
    std::vector<std::int32_t> w2;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      const double own = share[c].at(keys[i]);
      double rival = 0;
      for (std::size_t o = 0; o < n; ++o) {
        if (o == c) continue;
        const auto it = share[o].find(keys[i]);
        if (it != share[o].end()) rival = std::max(rival, it->second);
      }
      const double factor = own > 0 ? std::max(0.0, 1.0 - rival / own) : 0.0;
      const auto w = static_cast<std::int32_t>(std::lround(weights[i] * factor * kContrastScale));
      if (w > 0) {
        k2.push_back(keys[i]);
        w2.push_back(w);
      }
    }
    if (k2.empty()) {
      out.push_back(views[c]);
    } else {
      out.emplace_back(std::move(k2), std::move(w2), views[c].measure());
    }
  }
  return out;
}

}  // namespace verbd
