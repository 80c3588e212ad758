#include "core/teach/teach_experiment.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <optional>
#include <thread>

namespace verbd {

TeachingOptions teach_experiment_options(const TeachExperimentSettings& s) {
  TeachingOptions options;
  options.execute.uct.iterations = s.iterations;
  options.execute.uct.threads = 1;
  options.max_actions = s.max_actions;
  options.ml.depth = s.ml_depth;
  options.ml.threads = 1;
  options.fraction = s.fraction;
  options.generalization = s.generalization;
  options.generalization_seed = s.seed;
  options.generalization_offset = s.generalization_offset;
  options.generalization_family = s.generalization_family;
  return options;
}

std::vector<TrajectoryJob> trajectory_jobs(const TeachExperimentSettings& s, const DemonstrationSet& demos) {
  auto cost_rank = [](TeachModel m) { return m == TeachModel::kMl ? 0 : m == TeachModel::kCore ? 1 : 2; };
  std::vector<TeachModel> by_cost = s.models;
  std::stable_sort(by_cost.begin(), by_cost.end(),
                   [&](TeachModel x, TeachModel y) { return cost_rank(x) < cost_rank(y); });
  std::vector<TrajectoryJob> jobs;
  for (TeachModel model : by_cost) {
    for (std::int32_t n = 0; n < s.trajectories; ++n) {
      for (const auto& verb : s.verbs) {
        const auto it = demos.by_verb.find(verb);
        const auto own = it == demos.by_verb.end() ? 0 : static_cast<std::int32_t>(it->second.size());
        jobs.push_back({verb, model, n, own + s.generalization});
      }
    }
  }
  return jobs;
}

std::int32_t trajectory_threads(std::int32_t threads, std::size_t jobs) {
  return std::max<std::int32_t>(
      1, std::min<std::int32_t>(threads, static_cast<std::int32_t>(std::max<std::size_t>(jobs, 1))));
}

Status run_trajectories(const DemonstrationSet& demos, const SymbolTable& symbols,
                        const std::vector<TrajectoryJob>& jobs, const TeachExperimentSettings& settings,
                        std::int32_t threads, const TrajectoryCallbacks& callbacks) {
  using Clock = std::chrono::steady_clock;
  const TeachingOptions options = teach_experiment_options(settings);
  std::atomic<std::size_t> next{0};
  std::atomic<bool> cancel{false};
  std::mutex error_mu;
  std::optional<Error> first_error;
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= jobs.size() || cancel.load()) return;
      const TrajectoryJob& job = jobs[i];
      const auto t0 = Clock::now();
      auto r = run_trajectory(demos, symbols, job.verb, job.model, trajectory_seed(settings.seed, job.n), options,
                              &cancel, [&](std::int32_t, std::int32_t) {
                                if (callbacks.episode) callbacks.episode();
                              });
      Status done = r ? Status::Ok() : Status(r.error());
      if (r && callbacks.finished) {
        done = callbacks.finished(job, *r, std::chrono::duration<double>(Clock::now() - t0).count());
      }
      if (done) continue;
      const std::string error = done.error().describe();
      std::lock_guard lock(error_mu);
      // Once one trajectory failed, the others end "cancelled": not news.
      if (!first_error && !(cancel.load() && error.find("cancelled") != std::string::npos)) {
        first_error = Error{done.error().code,
                            job.verb + " " + std::string(teach_model_name(job.model)) + " trajectory " +
                                std::to_string(job.n) + ": " + error};
      }
      cancel = true;
      return;
    }
  };
  const std::int32_t n = trajectory_threads(threads, jobs.size());
  std::vector<std::thread> pool;
  for (std::int32_t t = 0; t < n; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (first_error) return *first_error;
  return Status::Ok();
}

std::string curve_table(const std::vector<CurveSummary>& curves) {
  auto opt = [](const std::optional<double>& x) {
    char buf[16];
    if (!x) return std::string("-");
    std::snprintf(buf, sizeof buf, "%.2f", *x);
    return std::string(buf);
  };
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%-10s %-5s %6s %6s %6s %6s %10s %8s\n", "verb", "model", "P_fin", "P_mean",
                "F1_fin", "F1_mean", "plan_ms", "general");
  out += line;
  for (const auto& c : curves) {
    std::snprintf(line, sizeof line, "%-10s %-5s %6.2f %6.2f %6s %6s %10.1f %8s\n", c.verb.c_str(), c.model.c_str(),
                  c.final_p_success, c.mean_p_success, opt(c.final_f1).c_str(), opt(c.mean_f1).c_str(),
                  c.mean_planning_ms, opt(c.generalization_rate).c_str());
    out += line;
  }
  return out;
}

}  // namespace verbd
