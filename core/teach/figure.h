// The learning-curve figure of the teaching experiment, the paper's Figure 2
// layout: a 2 × V grid of panels, one column per verb, P(success) per
// episode in the top row and recognition F1 in the bottom row, one curve
// per model with standard-error bars, axes with ticks and labels, and a
// legend. Episodes 1…N−1 are drawn (episode 0 precedes any demonstration;
// learning_curve.h); a model without F1 (ml) has no curve in the bottom row.
//
// Hand-written SVG 1.1, self-contained (no scripts, no external fonts).
// Each panel is a <g class="panel">, each curve a <polyline class="curve">.
// Pure function; thread-safe.
#pragma once

#include <string>
#include <vector>

#include "core/teach/learning_curve.h"

namespace verbd {

// `curves` holds any number of verb × model summaries; columns follow
// `verbs`, curves follow `models` (order and colour). A verb × model pair
// without a summary draws nothing.
std::string learning_curve_svg(const std::vector<CurveSummary>& curves, const std::vector<std::string>& verbs,
                               const std::vector<std::string>& models);

}  // namespace verbd
