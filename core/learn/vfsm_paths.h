// Internal to core/learn's Verb FSM files (the machine and its two
// learners): the normal form of a path. Not part of the public API.
#pragma once

#include "core/qual/state.h"

namespace verbd {

// Collapses repeats and trims empty states at both ends (an edge labelled
// with the empty set fires on any state, so a leading or trailing one
// carries nothing). An empty state inside a path stays: it is a wait — its
// node loops on every state — between the stages around it, as in go_via's
// "touch the waypoint, …, touch the place".
Pmts normalise_path(const Pmts& path);

}  // namespace verbd
