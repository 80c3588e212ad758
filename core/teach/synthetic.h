// Generated labelled fluent data sets, for tests, benchmarks and for running
// the classification experiment on a machine without the authors' data.
// Deterministic for a seed. Pure functions (they intern into the given table).
#pragma once

#include <cstdint>

#include "core/qual/episode.h"
#include "core/qual/symbol_table.h"

namespace verbd {

// Classes that use exactly the same propositions, each exactly once per
// episode, and differ only in the temporal order in which they happen: a
// bag-of-propositions model cannot tell them apart. Each class has its own
// order (a permutation of the propositions); episodes jitter durations and
// gaps and add `noise` extra fluents at random times.
struct OrderDatasetOptions {
  std::int32_t classes = 4;
  std::int32_t per_class = 20;
  std::int32_t propositions = 6;
  std::int32_t noise = 2;
  std::uint64_t seed = 1;
};
Dataset make_order_dataset(SymbolTable& symbols, const OrderDatasetOptions& options);

// Long episodes like those of long 2-D simulations: several parallel tracks
// of back-to-back fluents over a vocabulary of `vocabulary` propositions.
// Each class has a template; an episode replaces a fraction `noise` of the
// template's fluents by random ones and jitters the durations. The number of
// fluents is chosen so that the qualitative sequence (window 5) has about
// `target_tokens` tokens.
struct LongDatasetOptions {
  std::int32_t classes = 6;
  std::int32_t per_class = 20;
  std::int32_t target_tokens = 20000;
  std::int32_t vocabulary = 300;
  std::int32_t tracks = 4;
  double noise = 0.2;
  std::uint64_t seed = 1;
};
Dataset make_long_dataset(SymbolTable& symbols, const LongDatasetOptions& options);

// Two agents in a square room, one pursuing the other, who runs away; each
// agent's x and y as discretised level fluents ("x(agent1)=3"), as in long
// 2-D multi-agent simulations. Class `chase`: agent1 pursues agent2; class
// `flee`: agent2 pursues agent1. Episode k of flee is episode k of chase with
// the two agents' names exchanged: every token one class has, the other has
// with the agents exchanged, so only who moves towards whom tells them apart
// — the confusion of chase and flee, built on purpose.
struct PursuitDatasetOptions {
  std::int32_t per_class = 20;
  std::int32_t steps = 400;
  std::int32_t levels = 10;      // per axis
  double room = 20.0;            // side, metres
  double pursuer_speed = 0.22;   // metres per step
  double evader_speed = 0.20;
  double heading_noise = 0.35;   // radians, uniform in ±this
  std::uint64_t seed = 1;
};
Dataset make_pursuit_dataset(SymbolTable& symbols, const PursuitDatasetOptions& options);

}  // namespace verbd
