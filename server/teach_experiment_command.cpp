// `verbd teach-experiment`: the learning-curve experiment of the teaching
// protocol (core/teach/teaching.h), the paper's Figure 2. The runner — every
// (verb × model × trajectory) learning trajectory on a pool of threads, each
// single-threaded so results do not depend on --threads — is
// core/teach/teach_experiment.h; this command holds the settings, the files
// and the resume. It writes into --out:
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
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "core/teach/figure.h"
#include "core/teach/learning_curve.h"
#include "core/teach/teach_experiment.h"
#include "server/atomic_file.h"
#include "server/commands.h"
#include "server/progress_bar.h"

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
  std::optional<std::int32_t> max_actions;  // nullopt: each scene's horizon
  std::string family = "teacher";           // of the generated scenarios (training and generalization)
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
          {"max_actions", a.max_actions ? nlohmann::json(*a.max_actions) : nlohmann::json("scene")},
          {"family", a.family},
          {"generalization", a.generalization},
          {"ml_depth", a.ml_depth},
          {"fraction", a.fraction}};
}

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// A trajectory's result files.
fs::path trajectory_file(const fs::path& out, const TrajectoryJob& job, const char* ext) {
  return out / job.verb / std::string(teach_model_name(job.model)) / ("trajectory-" + std::to_string(job.n) + ext);
}

// "go sig trajectory 3: 12/20 episodes successful, last success, …".
std::string finished_line(const TrajectoryJob& job, const TrajectoryResult& r, double seconds) {
  std::int32_t successes = 0;
  for (const auto& e : r.episodes) successes += e.label == Label::kSuccess;
  std::ostringstream line;
  line << job.verb << " " << teach_model_name(job.model) << " trajectory " << job.n << ": " << successes << "/"
       << r.episodes.size() << " episodes successful, last " << label_name(r.episodes.back().label);
  if (r.generalization.scenarios > 0) {
    line << ", generalization " << r.generalization.success << "/" << r.generalization.scenarios;
  }
  line << " (" << format_duration(seconds) << ")";
  return line.str();
}

// Refuses an --out folder holding another run's settings. Returns the exit
// code on refusal, 0 to go on.
int check_config(const fs::path& path, const nlohmann::json& config) {
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    if (Status st = write_file_atomically(path, config.dump(2) + "\n"); !st) {
      std::cerr << kName << ": " << st.error().describe() << "\n";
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
  const sim::ScenarioFamily family = *sim::parse_family(a.family);  // checked by the flag
  auto demos = teacher_demonstrations(scenarios, load, symbols, a.generated, a.seed, family);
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

  TeachExperimentSettings settings;
  settings.verbs = a.verbs;
  for (const auto& m : a.models) settings.models.push_back(*parse_teach_model(m));  // checked by the flag
  settings.trajectories = a.trajectories;
  settings.seed = a.seed;
  settings.iterations = a.iterations;
  settings.max_actions = a.max_actions;
  settings.generalization_family = family;
  settings.generalization = a.generalization;
  settings.ml_depth = a.ml_depth;
  settings.fraction = a.fraction;
  // Generated training scenarios are indices 0…generated−1 of the stream
  // --seed: the generalization ones start after them.
  settings.generalization_offset = scenarios == "generated" ? a.generated : 0;

  // A trajectory whose files exist finished in an earlier run.
  const std::vector<TrajectoryJob> all = trajectory_jobs(settings, *demos);
  std::vector<TrajectoryJob> todo;
  for (const auto& j : all) {
    fs::create_directories(trajectory_file(out, j, "").parent_path(), ec);
    if (!(fs::exists(trajectory_file(out, j, ".csv"), ec) && fs::exists(trajectory_file(out, j, ".json"), ec))) {
      todo.push_back(j);
    }
  }
  const std::int32_t threads = trajectory_threads(a.threads, todo.size());
  std::cerr << kName << ": " << all.size() << " trajectories (" << a.verbs.size() << " verbs x " << a.models.size()
            << " models x " << a.trajectories << ")";
  if (all.size() != todo.size()) std::cerr << ", skipped " << all.size() - todo.size() << " finished earlier";
  std::cerr << "; running " << todo.size() << " on " << threads << " threads\n";

  std::int64_t total_episodes = 0;
  for (const auto& j : todo) total_episodes += j.episodes;
  ProgressBar progress(kName, todo.size(), total_episodes, "trajectories", "episodes");
  TrajectoryCallbacks callbacks;
  callbacks.episode = [&] { progress.unit(); };
  // The JSON first, the CSV last: a trajectory whose CSV exists is done.
  callbacks.finished = [&](const TrajectoryJob& job, const TrajectoryResult& r, double seconds) -> Status {
    const nlohmann::json side = {{"format", "verbd.teach-trajectory/1"},
                                 {"verb", job.verb},
                                 {"model", std::string(teach_model_name(job.model))},
                                 {"trajectory", job.n},
                                 {"order_seed", r.order_seed},
                                 {"generalization", to_json(r.generalization)}};
    if (Status st = write_file_atomically(trajectory_file(out, job, ".json"), side.dump(2) + "\n"); !st) return st;
    if (Status st = write_file_atomically(trajectory_file(out, job, ".csv"), trajectory_csv(r.episodes)); !st) {
      return st;
    }
    progress.job_done(finished_line(job, r, seconds));
    return Status::Ok();
  };
  const Status run = run_trajectories(*demos, symbols, todo, settings, threads, callbacks);
  progress.end();
  if (!run) {
    std::cerr << kName << ": " << run.error().message << "\n"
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
        if (j.verb != verb || teach_model_name(j.model) != model) continue;
        const fs::path csv = trajectory_file(out, j, ".csv"), json = trajectory_file(out, j, ".json");
        auto e = parse_trajectory_csv(read_file(csv), csv.string());
        const auto side = nlohmann::json::parse(read_file(json), nullptr, false);
        auto g = side.is_object() && side.contains("generalization")
                     ? generalization_from_json(side["generalization"])
                     : Result<GeneralizationResult>(Error{"not a trajectory file", json.string()});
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
  Status written = write_file_atomically(out / "summary.json", summary.dump(2) + "\n");
  if (written) written = write_file_atomically(out / "figure.svg", learning_curve_svg(curves, a.verbs, a.models));
  if (!written) {
    std::cerr << kName << ": " << written.error().describe() << "\n";
    return 1;
  }

  // The table, on stdout.
  std::fputs(curve_table(curves).c_str(), stdout);
  std::printf("wrote %s and %s in %s\n", (out / "summary.json").c_str(), (out / "figure.svg").c_str(),
              format_duration(std::chrono::duration<double>(Clock::now() - started).count()).c_str());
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
  cmd->add_option("--max-actions", args->max_actions, "Actions per execution (default: each scene's horizon, see README)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--family", args->family,
                  "Family of the generated scenarios (--scenarios generated, and the generalization check): "
                  "teacher or hard")
      ->capture_default_str()
      ->check(CLI::IsMember(sim::kFamilyNames));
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
