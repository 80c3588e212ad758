// `verbd teach-experiment`: the learning-curve experiment of the teaching
// protocol (core/teach/teaching.h), the paper's Figure 2. Runs every
// (verb × model × trajectory) learning trajectory on a pool of threads —
// each trajectory single-threaded, so results do not depend on --threads —
// and writes into --out:
//   config.json                         the settings (a rerun must match them;
//                                       it may choose other verbs, models or
//                                       trajectory counts: they only pick
//                                       which trajectories run and are summed)
//   <verb>/<model>/trajectory-<n>.csv   per episode (learning_curve.h)
//   <verb>/<model>/trajectory-<n>.json  its generalization result (§2b)
//   summary.json, figure.svg            over all trajectories of the settings
// Every file is written to a temporary name and renamed, and the CSV last:
// a trajectory whose CSV exists is finished and skipped on a rerun, so an
// interrupted run resumes where it stopped.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "core/teach/figure.h"
#include "core/teach/learning_curve.h"
#include "core/teach/teaching.h"
#include "server/commands.h"

namespace verbd::cli {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct TeachExperimentArgs {
  std::vector<std::string> verbs = {"go", "go_via", "follow", "intercept", "avoid"};
  std::vector<std::string> models = {"sig", "core", "ml"};
  std::int32_t trajectories = 15;
  std::string scenarios;
  std::size_t generated = 30;
  std::uint64_t seed = 1;
  std::int32_t threads = static_cast<std::int32_t>(std::max(1u, std::thread::hardware_concurrency()));
  std::int32_t iterations = execution_uct_defaults().iterations;
  std::int32_t max_actions = 30;
  std::int32_t generalization = 50;
  std::int32_t ml_depth = 4;
  double fraction = 0.8;
  std::string out;
};

constexpr const char* kName = "verbd teach-experiment";

// The settings a trajectory's result depends on, plus which trajectories
// the run is made of; --threads is not among them.
nlohmann::json config_json(const TeachExperimentArgs& a, const std::string& scenarios) {
  return {{"format", "verbd.teach-experiment/1"},
          {"verbs", a.verbs},
          {"models", a.models},
          {"trajectories", a.trajectories},
          {"scenarios", scenarios},
          {"generated", scenarios == "generated" ? nlohmann::json(a.generated) : nlohmann::json(nullptr)},
          {"seed", a.seed},
          {"iterations", a.iterations},
          {"max_actions", a.max_actions},
          {"generalization", a.generalization},
          {"ml_depth", a.ml_depth},
          {"fraction", a.fraction}};
}

// Writes `text` to `path` atomically: a temporary file beside it, renamed.
bool write_atomically(const fs::path& path, const std::string& text, std::string* error) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << text;
    f.flush();
    if (!f) {
      *error = "cannot write " + tmp.string();
      return false;
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    *error = "cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message();
    return false;
  }
  return true;
}

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string duration(double seconds) {
  const auto s = static_cast<long>(std::lround(seconds));
  char buf[32];
  if (s >= 3600) {
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  } else if (s >= 60) {
    std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%.1fs", seconds);
  }
  return buf;
}

struct Job {
  std::string verb, model;
  std::int32_t n = 0;
  std::int32_t episodes = 0;  // incl. generalization runs, for the progress bar
  fs::path csv, json;
};

// Progress on stderr: a redrawn bar on a terminal, one line per finished
// trajectory otherwise. Thread-safe.
class Progress {
 public:
  Progress(std::size_t jobs, std::int64_t total_episodes)
      : tty_(isatty(STDERR_FILENO) != 0), jobs_(jobs), total_(total_episodes), start_(Clock::now()) {}

  void episode() {
    std::lock_guard lock(mu_);
    ++done_episodes_;
    if (tty_) draw(false);
  }

  void finished(const Job& job, const TrajectoryResult& r, double seconds) {
    std::lock_guard lock(mu_);
    ++done_jobs_;
    std::int32_t successes = 0;
    for (const auto& e : r.episodes) successes += e.label == sim::Label::kSuccess;
    std::ostringstream line;
    line << kName << ": [" << done_jobs_ << "/" << jobs_ << "] " << job.verb << " " << job.model << " trajectory "
         << job.n << ": " << successes << "/" << r.episodes.size() << " episodes successful, last "
         << sim::label_name(r.episodes.back().label);
    if (r.generalization.scenarios > 0) {
      line << ", generalization " << r.generalization.success << "/" << r.generalization.scenarios;
    }
    line << " (" << duration(seconds) << ")";
    if (tty_) {
      std::cerr << "\r\033[K" << line.str() << "\n";
      draw(true);
    } else {
      std::cerr << line.str() << "\n";
    }
  }

  void end() {
    std::lock_guard lock(mu_);
    if (tty_ && jobs_ > 0) std::cerr << "\n";
  }

 private:
  void draw(bool force) {
    const auto now = Clock::now();
    if (!force && now - last_draw_ < std::chrono::milliseconds(200)) return;
    last_draw_ = now;
    const double f = total_ > 0 ? static_cast<double>(done_episodes_) / static_cast<double>(total_) : 1.0;
    const int width = 30;
    const int filled = static_cast<int>(f * width);
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    std::cerr << "\r\033[K[" << std::string(static_cast<std::size_t>(filled), '#')
              << std::string(static_cast<std::size_t>(width - filled), '.') << "] " << done_jobs_ << "/" << jobs_
              << " trajectories, " << static_cast<int>(f * 100) << "% of episodes, " << duration(elapsed)
              << " elapsed";
    if (f > 0.02 && f < 1) std::cerr << ", ~" << duration(elapsed / f - elapsed) << " left";
    std::cerr << std::flush;
  }

  std::mutex mu_;
  bool tty_;
  std::size_t jobs_, done_jobs_ = 0;
  std::int64_t total_, done_episodes_ = 0;
  Clock::time_point start_, last_draw_{};
};

// Refuses an --out folder holding another run's settings. Returns the exit
// code on refusal, 0 to go on.
int check_config(const fs::path& path, const nlohmann::json& config) {
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    std::string error;
    if (!write_atomically(path, config.dump(2) + "\n", &error)) {
      std::cerr << kName << ": " << error << "\n";
      return 1;
    }
    return 0;
  }
  const auto existing = nlohmann::json::parse(read_file(path), nullptr, false);
  if (!existing.is_object() || existing.value("format", "") != "verbd.teach-experiment/1") {
    std::cerr << kName << ": " << path.string()
              << " is not a teach-experiment config (\"format\": \"verbd.teach-experiment/1\"); choose another --out\n";
    return 2;
  }
  std::vector<std::string> diffs;
  for (const auto& [key, value] : config.items()) {
    // Which trajectories a run is made of: any, since each trajectory's
    // result depends only on the other settings (and its verb, model, index).
    if (key == "verbs" || key == "models" || key == "trajectories") continue;
    const auto it = existing.find(key);
    if (it == existing.end() || *it != value) {
      diffs.push_back(key + ": " + (it == existing.end() ? std::string("absent") : it->dump()) + " there, " +
                      value.dump() + " now");
    }
  }
  if (diffs.empty()) return 0;
  std::cerr << kName << ": refusing to mix settings: " << path.parent_path().string()
            << " holds a run made with other settings (" << path.string() << "):\n";
  for (const auto& d : diffs) std::cerr << "  " << d << "\n";
  std::cerr << "rerun with the same settings to resume it, or choose another --out\n";
  return 2;
}

int run_teach_experiment(TeachExperimentArgs a) {
  const auto started = Clock::now();
  // The scenarios: a folder of teacher files or generated ones.
  std::string scenarios = a.scenarios;
  std::error_code ec;
  if (scenarios != "generated") {
    if (!fs::is_directory(scenarios, ec)) {
      std::cerr << kName << ": --scenarios: '" << scenarios
                << "' is not a folder of teacher files (<verb>.yaml) nor 'generated'\n";
      return 2;
    }
    scenarios = fs::canonical(scenarios, ec).string();
  }
  for (const auto& m : a.models) {
    if (std::count(a.models.begin(), a.models.end(), m) > 1) {
      std::cerr << kName << ": --models: '" << m << "' is listed twice\n";
      return 2;
    }
  }
  for (const auto& v : a.verbs) {
    if (std::count(a.verbs.begin(), a.verbs.end(), v) > 1) {
      std::cerr << kName << ": --verbs: '" << v << "' is listed twice\n";
      return 2;
    }
  }

  const fs::path out = a.out;
  fs::create_directories(out, ec);
  if (ec) {
    std::cerr << kName << ": --out: cannot create " << out.string() << ": " << ec.message() << "\n";
    return 1;
  }
  // One run at a time per folder.
  const int lock_fd = ::open((out / ".lock").c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (lock_fd < 0 || ::flock(lock_fd, LOCK_EX | LOCK_NB) != 0) {
    std::cerr << kName << ": another teach-experiment is running on " << out.string() << "\n";
    return 1;
  }
  const nlohmann::json config = config_json(a, scenarios);
  if (const int rc = check_config(out / "config.json", config); rc != 0) return rc;

  // Demonstrations: the verbs taught, and every other experiment verb the
  // source has, as the recognition test's negatives.
  std::vector<std::string> load = a.verbs;
  for (const auto& v : kExperimentVerbs) {
    if (std::find(load.begin(), load.end(), v) != load.end()) continue;
    if (scenarios == "generated" || fs::exists(fs::path(scenarios) / (v + ".yaml"), ec)) load.push_back(v);
  }
  SymbolTable symbols;
  auto demos = teacher_demonstrations(scenarios, load, symbols, a.generated, a.seed);
  if (!demos) {
    std::cerr << kName << ": " << demos.error().describe() << "\n";
    return 1;
  }
  for (const auto& s : demos->skipped) std::cerr << kName << ": skipped " << s << "\n";
  for (const auto& v : a.verbs) {
    if (demos->by_verb[v].size() < 2) {
      std::cerr << kName << ": " << v << ": needs at least 2 scenarios whose teacher demonstration succeeds, has "
                << demos->by_verb[v].size() << "\n";
      return 1;
    }
  }

  TeachingOptions options;
  options.execute.uct.iterations = a.iterations;
  options.execute.uct.threads = 1;
  options.execute.max_actions = a.max_actions;
  options.ml.depth = a.ml_depth;
  options.ml.threads = 1;
  options.fraction = a.fraction;
  options.generalization = a.generalization;
  options.generalization_seed = a.seed;
  // Generated training scenarios are indices 0…generated−1 of the stream
  // --seed: the generalization ones start after them.
  options.generalization_offset = scenarios == "generated" ? a.generated : 0;

  // Jobs, the slowest model first so the pool ends together.
  std::vector<Job> all, todo;
  auto cost_rank = [](const std::string& m) { return m == "ml" ? 0 : m == "core" ? 1 : 2; };
  std::vector<std::string> by_cost = a.models;
  std::stable_sort(by_cost.begin(), by_cost.end(),
                   [&](const auto& x, const auto& y) { return cost_rank(x) < cost_rank(y); });
  for (const auto& model : by_cost) {
    for (std::int32_t n = 0; n < a.trajectories; ++n) {
      for (const auto& verb : a.verbs) {
        Job j{verb, model, n, static_cast<std::int32_t>(demos->by_verb[verb].size()) + a.generalization, {}, {}};
        const fs::path dir = out / verb / model;
        fs::create_directories(dir, ec);
        j.csv = dir / ("trajectory-" + std::to_string(n) + ".csv");
        j.json = dir / ("trajectory-" + std::to_string(n) + ".json");
        all.push_back(j);
        if (!(fs::exists(j.csv, ec) && fs::exists(j.json, ec))) todo.push_back(j);
      }
    }
  }
  const std::int32_t threads = std::max<std::int32_t>(1, std::min<std::int32_t>(a.threads, static_cast<std::int32_t>(std::max<std::size_t>(todo.size(), 1))));
  std::cerr << kName << ": " << all.size() << " trajectories (" << a.verbs.size() << " verbs x " << a.models.size()
            << " models x " << a.trajectories << ")";
  if (all.size() != todo.size()) std::cerr << ", skipped " << all.size() - todo.size() << " finished earlier";
  std::cerr << "; running " << todo.size() << " on " << threads << " threads\n";

  std::int64_t total_episodes = 0;
  for (const auto& j : todo) total_episodes += j.episodes;
  Progress progress(todo.size(), total_episodes);
  std::atomic<std::size_t> next{0};
  std::atomic<bool> cancel{false};
  std::mutex error_mu;
  std::string first_error;
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= todo.size() || cancel.load()) return;
      const Job& job = todo[i];
      const auto t0 = Clock::now();
      auto r = run_trajectory(*demos, symbols, job.verb, *parse_teach_model(job.model),
                              trajectory_seed(a.seed, job.n), options, &cancel,
                              [&](std::int32_t, std::int32_t) { progress.episode(); });
      std::string error;
      if (r) {
        const nlohmann::json side = {{"format", "verbd.teach-trajectory/1"},
                                     {"verb", job.verb},
                                     {"model", job.model},
                                     {"trajectory", job.n},
                                     {"order_seed", r->order_seed},
                                     {"generalization", to_json(r->generalization)}};
        if (write_atomically(job.json, side.dump(2) + "\n", &error) &&
            write_atomically(job.csv, trajectory_csv(r->episodes), &error)) {
          progress.finished(job, *r, std::chrono::duration<double>(Clock::now() - t0).count());
          continue;
        }
      } else {
        error = r.error().describe();
      }
      std::lock_guard lock(error_mu);
      if (first_error.empty() && !(cancel.load() && error.find("cancelled") != std::string::npos)) {
        first_error = job.verb + " " + job.model + " trajectory " + std::to_string(job.n) + ": " + error;
      }
      cancel = true;
      return;
    }
  };
  std::vector<std::thread> pool;
  for (std::int32_t t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  progress.end();
  if (!first_error.empty()) {
    std::cerr << kName << ": " << first_error << "\n"
              << kName << ": finished trajectories are kept; rerun the same command to resume\n";
    return 1;
  }

  // The summary and the figure, from every trajectory's files.
  std::vector<CurveSummary> curves;
  for (const auto& verb : a.verbs) {
    for (const auto& model : a.models) {
      std::vector<std::vector<EpisodeRecord>> episodes;
      std::vector<GeneralizationResult> gen;
      for (const auto& j : all) {
        if (j.verb != verb || j.model != model) continue;
        auto e = parse_trajectory_csv(read_file(j.csv), j.csv.string());
        const auto side = nlohmann::json::parse(read_file(j.json), nullptr, false);
        auto g = side.is_object() && side.contains("generalization")
                     ? generalization_from_json(side["generalization"])
                     : Result<GeneralizationResult>(Error{"not a trajectory file", j.json.string()});
        if (!e || !g) {
          std::cerr << kName << ": " << (e ? g.error() : e.error()).describe()
                    << " (delete it to rerun that trajectory)\n";
          return 1;
        }
        episodes.push_back(std::move(e).value());
        gen.push_back(*g);
      }
      curves.push_back(summarize_curve(verb, model, episodes, gen));
    }
  }
  nlohmann::json summary = {{"format", "verbd.teach-summary/1"}, {"config", config}, {"curves", nlohmann::json::array()}};
  for (const auto& c : curves) summary["curves"].push_back(to_json(c));
  std::string error;
  if (!write_atomically(out / "summary.json", summary.dump(2) + "\n", &error) ||
      !write_atomically(out / "figure.svg", learning_curve_svg(curves, a.verbs, a.models), &error)) {
    std::cerr << kName << ": " << error << "\n";
    return 1;
  }

  // The table, on stdout.
  auto opt = [](const std::optional<double>& x) {
    char buf[16];
    if (!x) return std::string("-");
    std::snprintf(buf, sizeof buf, "%.2f", *x);
    return std::string(buf);
  };
  std::printf("%-10s %-5s %6s %6s %6s %6s %10s %8s\n", "verb", "model", "P_fin", "P_mean", "F1_fin", "F1_mean",
              "plan_ms", "general");
  for (const auto& c : curves) {
    std::printf("%-10s %-5s %6.2f %6.2f %6s %6s %10.1f %8s\n", c.verb.c_str(), c.model.c_str(), c.final_p_success,
                c.mean_p_success, opt(c.final_f1).c_str(), opt(c.mean_f1).c_str(), c.mean_planning_ms,
                opt(c.generalization_rate).c_str());
  }
  std::printf("wrote %s and %s in %s\n", (out / "summary.json").c_str(), (out / "figure.svg").c_str(),
              duration(std::chrono::duration<double>(Clock::now() - started).count()).c_str());
  return 0;
}

}  // namespace

void add_teach_experiment(CLI::App& app, Runner& run) {
  auto args = std::make_shared<TeachExperimentArgs>();
  auto* cmd = app.add_subcommand(
      "teach-experiment",
      "Learning curves of the teaching protocol (the paper's Figure 2): per verb, model and trajectory, teach "
      "the robot one scenario at a time; write CSVs, summary.json and figure.svg; resumable");
  cmd->add_option("--verbs", args->verbs, "Verbs, comma-separated")
      ->delimiter(',')
      ->capture_default_str()
      ->check(CLI::IsMember(kExperimentVerbs));
  cmd->add_option("--models", args->models, "Models, comma-separated: sig, core, ml")
      ->delimiter(',')
      ->capture_default_str()
      ->check(CLI::IsMember(kTeachModels));
  cmd->add_option("--trajectories", args->trajectories, "Learning trajectories per verb and model")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--scenarios", args->scenarios,
                  "A folder of teacher files <verb>.yaml (e.g. ../shared/data/teacher/ww2d) or 'generated'")
      ->required();
  cmd->add_option("--generated", args->generated, "Scenarios per verb with --scenarios generated")
      ->capture_default_str()
      ->check(CLI::Range(2, 10000));
  cmd->add_option("--seed", args->seed, "Seed of the scenario orders, planners and generated scenarios")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "Trajectories run in parallel (default: all cores)")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd->add_option("--iterations", args->iterations, "UCT simulations per decision (sig, core)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--max-actions", args->max_actions, "Actions per execution")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--generalization", args->generalization,
                  "Generated scenarios, never trained on, the final model of each trajectory is executed on "
                  "(0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 10000));
  cmd->add_option("--ml-depth", args->ml_depth, "Look-ahead depth of the ML planner")
      ->capture_default_str()
      ->check(CLI::Range(1, 6));
  cmd->add_option("--fraction", args->fraction, "sig: the signature's token fraction")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--out", args->out, "Output folder (created; an existing one is resumed)")->required();
  cmd->callback([args, &run] { run = [args] { return run_teach_experiment(*args); }; });
}

}  // namespace verbd::cli
