// Contrast: the signatures of competing classes re-weighted against each
// other, so that the tokens a class shares with another weigh less than the
// ones that tell it apart (chase and flee share most of their tokens, with
// the agents exchanged). For class c with n_c training sequences and view
// weights w_c, the share of its sequences that hold key k is estimated as
//   f_c(k) = Σ_{i: key_i = k} w_c(i) / n_c
// and each token i of c keeps
//   w'_c(i) = w_c(i) · max(0, 1 − max_{c' ≠ c} f_{c'}(key_i) / f_c(key_i)),
// scaled by kContrastScale and rounded (weights stay integers). A token every
// other class holds as often weighs 0 and is dropped; a view left with no
// token keeps its original weights. Pure function.
#pragma once

#include <cstdint>
#include <vector>

#include "core/learn/signature.h"

namespace verbd {

inline constexpr std::int32_t kContrastScale = 100;

// `views[c]` and `counts[c]` (its training sequences) for every class
// competing for a sequence; the result in the same order.
std::vector<SignatureView> contrast_views(const std::vector<SignatureView>& views,
                                          const std::vector<std::int32_t>& counts);

}  // namespace verbd
