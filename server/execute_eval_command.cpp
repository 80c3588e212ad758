#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "core/sim/generator.h"
#include "core/teach/execute_eval.h"
#include "server/commands.h"

namespace verbd::cli {

namespace {

struct ExecuteEvalArgs {
  ExecuteEvalOptions eval;
  std::string model = "sig";
  std::string scenarios;
  std::size_t generated = 20;
  std::string family = "teacher";
  std::uint64_t seed = 1;
  bool json = false;
};

int run_execute_eval(ExecuteEvalArgs args) {
  args.eval.model = *parse_teach_model(args.model);  // checked by the flag
  args.eval.execute.uct.seed = args.seed;
  args.eval.ml_plan.threads = args.eval.execute.uct.threads;
  SymbolTable symbols;
  auto demos = teacher_demonstrations(args.scenarios, {args.eval.verb}, symbols, args.generated, args.seed,
                                      *sim::parse_family(args.family));
  if (!demos) {
    std::cerr << "verbd execute-eval: " << demos.error().describe() << "\n";
    return 1;
  }
  for (const auto& s : demos->skipped) std::cerr << "verbd execute-eval: skipped " << s << "\n";
  const bool tty = isatty(STDERR_FILENO);
  auto report = execute_eval(*demos, symbols, args.eval, [&](int i, int n) {
    if (tty) {
      std::cerr << "\rscenario " << i << "/" << n << std::flush;
      if (i == n) std::cerr << "\n";
    } else {
      std::cerr << "verbd execute-eval: scenario " << i << "/" << n << " done\n";
    }
  });
  if (!report) {
    std::cerr << "verbd execute-eval: " << report.error().describe() << "\n";
    return 2;
  }
  if (args.json) {
    std::cout << to_json(*report).dump() << "\n";
  } else {
    std::cout << report->verb << " (" << report->model << "), leave-one-out over "
              << report->scenarios << " scenarios: " << report->success << " success, "
              << report->violation << " violation, " << report->neither << " neither; "
              << report->mean_planning_seconds << " s of planning per episode, horizon "
              << report->mean_max_actions << " actions on average\n";
  }
  return 0;
}

}  // namespace

void add_execute_eval(CLI::App& app, Runner& run) {
  auto args = std::make_shared<ExecuteEvalArgs>();
  auto* cmd = app.add_subcommand(
      "execute-eval",
      "Leave-one-out execution: learn the verb from the other scenarios' teacher demonstrations, "
      "execute it with UCT (ml: the ML look-ahead) on the held-out one, label the result with the validator");
  cmd->add_option("--verb", args->eval.verb, "The verb")->required()->check(CLI::IsMember(kExperimentVerbs));
  cmd->add_option("--model", args->model, "sig, sig-paper or core (Verb FSM learner, UCT), or ml (the Kollar baseline)")
      ->capture_default_str()
      ->check(CLI::IsMember(kTeachModels));
  cmd->add_option("--scenarios", args->scenarios,
                  "A teacher file (e.g. ../shared/data/teacher/ww2d/go.yaml), a folder of them, or "
                  "'generated'")
      ->required();
  cmd->add_option("--generated", args->generated, "Scenarios with --scenarios generated")->capture_default_str();
  cmd->add_option("--family", args->family, "With --scenarios generated: teacher (the teacher files' shape) or hard")
      ->capture_default_str()
      ->check(CLI::IsMember(sim::kFamilyNames));
  cmd->add_option("--iterations", args->eval.execute.uct.iterations, "UCT simulations per decision")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--depth", args->eval.ml_plan.depth, "ml: look-ahead depth (9^depth leaves per decision)")
      ->capture_default_str()
      ->check(CLI::Range(1, 6));
  cmd->add_option("--threads", args->eval.execute.uct.threads,
                  "Planner threads (root-parallel UCT; ml: the 9 first actions' subtrees)")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  cmd->add_option("--max-actions", args->eval.max_actions, "Actions per episode (default: each scene's horizon, see README)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", args->seed, "Planner seed")->capture_default_str();
  cmd->add_flag("--json", args->json, "Print one JSON object");
  cmd->callback([args, &run] { run = [args] { return run_execute_eval(*args); }; });
}

}  // namespace verbd::cli
