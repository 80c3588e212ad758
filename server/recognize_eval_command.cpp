#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/sim/generator.h"
#include "core/teach/recognize_eval.h"
#include "server/commands.h"

namespace verbd::cli {

namespace {

struct RecognizeEvalArgs {
  RecognizeEvalOptions eval;
  std::string model = "sig";
  std::string scenarios = "../shared/data/teacher/ww2d";
  std::size_t generated = 30;
  std::string family = "teacher";
  bool json = false;
};

int run_recognize_eval(RecognizeEvalArgs args) {
  args.eval.model = *parse_vfsm_kind(args.model);
  std::erase(args.eval.forbid_relations, std::string("none"));
  SymbolTable symbols;
  auto demos = teacher_demonstrations(args.scenarios, kExperimentVerbs, symbols, args.generated,
                                      args.eval.seed, *sim::parse_family(args.family));
  if (!demos) {
    std::cerr << "verbd recognize-eval: " << demos.error().describe() << "\n";
    return 1;
  }
  for (const auto& s : demos->skipped) std::cerr << "verbd recognize-eval: skipped " << s << "\n";
  auto report = recognize_eval(*demos, symbols, args.eval);
  if (!report) {
    std::cerr << "verbd recognize-eval: " << report.error().describe() << "\n";
    return 2;
  }
  if (args.json) {
    std::cout << to_json(*report).dump() << "\n";
    return 0;
  }
  std::cout << "recognition of " << report->verb << " (" << report->model << " VFSM), "
            << report->trajectories << " learning trajectories over " << report->demonstrations
            << " demonstrations; 20 test traces per step\n"
            << "   k  precision  recall      F1  (se)\n"
            << std::fixed << std::setprecision(3);
  for (const auto& p : report->per_k) {
    std::cout << std::setw(4) << p.k << std::setw(11) << p.precision << std::setw(8) << p.recall
              << std::setw(8) << p.f1 << "  (" << p.f1_se << ")\n";
  }
  return 0;
}

}  // namespace

void add_recognize_eval(CLI::App& app, Runner& run) {
  auto args = std::make_shared<RecognizeEvalArgs>();
  auto* cmd = app.add_subcommand(
      "recognize-eval",
      "Recognition learning curve of a verb: precision, recall and F1 per number of teacher "
      "demonstrations, against the validators' gold labels");
  cmd->add_option("--verb", args->eval.verb, "The verb (go, go_via, follow, intercept, avoid, meet)")
      ->required()
      ->check(CLI::IsMember(kExperimentVerbs));
  cmd->add_option("--model", args->model,
                  "sig (signature-pruned VFSM), sig-paper (the paper's signature learner) or core (core paths)")
      ->capture_default_str()
      ->check(CLI::IsMember(kVfsmKindNames));
  cmd->add_option("--trajectories", args->eval.trajectories, "Learning trajectories (orders)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", args->eval.seed, "Seed of the orders and test draws")->capture_default_str();
  cmd->add_option("--scenarios", args->scenarios,
                  "Folder of teacher files (<verb>.yaml), or 'generated'")
      ->capture_default_str();
  cmd->add_option("--generated", args->generated, "Scenarios per verb with --scenarios generated")
      ->capture_default_str();
  cmd->add_option("--family", args->family, "With --scenarios generated: teacher (the teacher files' shape) or hard")
      ->capture_default_str()
      ->check(CLI::IsMember(sim::kFamilyNames));
  cmd->add_option("--fraction", args->eval.fraction,
                  "sig: keep Allen tokens seen in at least this fraction of the demonstrations")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--forbid", args->eval.forbid_relations,
                  "Relations whose unseen role-only propositions reject a trace (e.g. Collision); "
                  "--forbid none for the paper's recognizer")
      ->capture_default_str()
      ->delimiter(',');
  cmd->add_flag("--json", args->json, "Print one JSON object");
  cmd->callback([args, &run] { run = [args] { return run_recognize_eval(*args); }; });
}

}  // namespace verbd::cli
