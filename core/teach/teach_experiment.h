// The teaching experiment's runner (the paper's Figure 2, `verbd
// teach-experiment`): every (verb × model × trajectory) learning trajectory
// of the teaching protocol (teaching.h) run on a pool of threads, each
// trajectory single-threaded so that its result does not depend on the
// pool's size, plus the results table. Files, resume and progress display
// are the command's (server/teach_experiment_command.cpp); this is the part
// that decides what runs and in which order.
//
// Determinism: a trajectory's result depends only on the demonstrations, the
// settings, its verb, model and index (its order seed is
// trajectory_seed(seed, index)), never on which thread ran it or when.
// Thread-safety: run_trajectories calls its callbacks from the worker
// threads, concurrently; they must be thread-safe.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/qual/result.h"
#include "core/teach/demonstrations.h"
#include "core/teach/learning_curve.h"
#include "core/teach/teaching.h"

namespace verbd {

// What a teach-experiment run is made of and the settings its results
// depend on.
struct TeachExperimentSettings {
  std::vector<std::string> verbs;
  std::vector<TeachModel> models;
  std::int32_t trajectories = 15;
  std::uint64_t seed = 1;  // of the scenario orders, the planners, the generated scenarios
  std::int32_t iterations = execution_uct_defaults().iterations;
  std::optional<std::int32_t> max_actions;  // nullopt: each scene's horizon (sim::scene_horizon)
  std::int32_t generalization = 50;
  sim::ScenarioFamily generalization_family = sim::ScenarioFamily::kTeacher;
  std::int32_t ml_depth = 4;
  double fraction = 0.8;
  // The first generated generalization scenario's index: past the training
  // scenarios when those are generated from the same seed.
  std::uint64_t generalization_offset = 0;
};

// The teaching options of every trajectory: single-threaded planners.
TeachingOptions teach_experiment_options(const TeachExperimentSettings& s);

// One learning trajectory: verb, model and index; `episodes` counts its
// teaching episodes and generalization runs (for progress).
struct TrajectoryJob {
  std::string verb;
  TeachModel model = TeachModel::kSignature;
  std::int32_t n = 0;
  std::int32_t episodes = 0;
};

// Every trajectory of the settings, the slowest model first (ml, then core,
// then the signature models), so that a pool's threads finish together;
// within a model by index, then verb in the given order.
std::vector<TrajectoryJob> trajectory_jobs(const TeachExperimentSettings& s, const DemonstrationSet& demos);

struct TrajectoryCallbacks {
  // After each episode of any trajectory. May be empty.
  std::function<void()> episode;
  // With each finished trajectory and its wall time; an error stops the run
  // like a failed trajectory. May be empty.
  std::function<Status(const TrajectoryJob&, const TrajectoryResult&, double seconds)> finished;
};

// The size of the pool for `jobs` with at most `threads`: at least 1, at
// most one per job.
std::int32_t trajectory_threads(std::int32_t threads, std::size_t jobs);

// Runs `jobs` on trajectory_threads(threads, jobs.size()) threads. On the first failure (of a
// trajectory or of `finished`) the others are cancelled and the error is
// returned, its message prefixed with "<verb> <model> trajectory <n>: ".
Status run_trajectories(const DemonstrationSet& demos, const SymbolTable& symbols,
                        const std::vector<TrajectoryJob>& jobs, const TeachExperimentSettings& settings,
                        std::int32_t threads, const TrajectoryCallbacks& callbacks = {});

// The table `verbd teach-experiment` prints: one row per curve with final
// and mean P(success) and F1, mean planning time and generalization rate.
std::string curve_table(const std::vector<CurveSummary>& curves);

}  // namespace verbd
