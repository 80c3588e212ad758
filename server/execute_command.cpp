// `verbd learn` and `verbd execute`: from the shared data to an executed
// verb in two commands. A model file is JSON:
//   {"format":"verbd.verb-model/1","verb","roles":[…],"kind":"sig|core",
//    "demonstrations":N,"positive":<verbd.vfsm/1>,"negative":<verbd.vfsm/1>}
// or, for the ML baseline (Kollar et al.),
//   {"format":"verbd.verb-model/1","verb","roles":[…],"kind":"ml",
//    "demonstrations":N,"ml":<verbd.ml/1>}
// executed with UCT (sig, core) or the ML look-ahead planner (ml).
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>

#include "core/learn/training.h"  // learn_vfsm, VfsmKind: the one training recipe
#include "core/learn/vfsm_dot.h"
#include "core/plan/execute.h"
#include "core/sim/scenario_yaml.h"
#include "core/teach/demonstrations.h"
#include "core/teach/recognize_eval.h"
#include "core/teach/teach_model.h"
#include "server/commands.h"

namespace verbd::cli {

namespace {

struct LearnArgs {
  std::string verb, scenarios, out, model = "sig";
  std::string dot;  // also write the machines as Graphviz DOT here; empty: no
  double fraction = 0.8;
};

int run_learn(const LearnArgs& a) {
  const TeachModel kind = *parse_teach_model(a.model);  // checked by the flag
  if (!a.dot.empty() && !vfsm_kind_of(kind)) {
    std::cerr << "verbd learn: --dot needs a Verb FSM model (sig, sig-paper, core); ml has no machine to draw\n";
    return 2;
  }
  SymbolTable symbols;
  auto demos = teacher_demonstrations(a.scenarios, {a.verb}, symbols);
  if (!demos) {
    std::cerr << "verbd learn: " << demos.error().describe() << "\n";
    return 1;
  }
  for (const auto& s : demos->skipped) std::cerr << "verbd learn: skipped " << s << "\n";
  const auto& own = demos->by_verb[a.verb];
  if (own.empty()) {
    std::cerr << "verbd learn: no successful teacher demonstration of " << a.verb << " in " << a.scenarios << "\n";
    return 1;
  }
  // A demonstration's trace is the teacher trajectory's states, one per step
  // (uncollapsed), as the ML model's fractions of time need.
  std::vector<Pmts> lifted;
  for (const auto& d : own) lifted.push_back(lift_trace(d.trace, *sim::bind_roles(d.scenario, a.verb), symbols));
  nlohmann::json model = {{"format", "verbd.verb-model/1"},
                          {"verb", a.verb},
                          {"roles", sim::find_verb(a.verb)->roles},
                          {"kind", a.model},
                          {"demonstrations", own.size()}};
  std::string summary;
  if (!vfsm_kind_of(kind)) {
    const MlModel ml = MlModel::fit(lifted);
    model["ml"] = ml.to_json(symbols);
    summary = std::to_string(ml.features().size()) + " features";
  } else {
    const Vfsm positive = learn_vfsm(*vfsm_kind_of(kind), lifted, symbols, a.fraction);
    const Vfsm negative;  // teacher demonstrations are all successes
    model["positive"] = positive.to_json(symbols);
    model["negative"] = negative.to_json(symbols);
    if (!a.dot.empty()) {
      std::ofstream dot(a.dot);
      dot << vfsm_pair_dot(a.verb, positive, negative, symbols);
      if (!dot) {
        std::cerr << "verbd learn: cannot write " << a.dot << "\n";
        return 1;
      }
    }
    auto count = [](std::size_t n, const char* what) {
      return std::to_string(n) + " " + what + (n == 1 ? "" : "s");
    };
    summary = count(positive.node_count(), "node") + ", " + count(positive.edge_count(), "edge");
  }
  std::ofstream out(a.out);
  out << model.dump(2) << "\n";
  if (!out) {
    std::cerr << "verbd learn: cannot write " << a.out << "\n";
    return 1;
  }
  std::cout << "learned " << a.verb << " (" << a.model << ") from " << own.size()
            << " teacher demonstrations: " << summary << "; wrote " << a.out << "\n";
  return 0;
}

struct ExecuteArgs {
  std::string verb, model, scenarios;
  std::size_t index = 0;
  std::string planner;  // a planner_name; empty: by the model's kind
  ExecuteOptions execute;
  MlPlanOptions ml;
  std::optional<std::int32_t> max_actions;  // nullopt: the scene's horizon
  bool json = false;
  bool uct_flags = false;  // --iterations or --seed given
  bool depth_flag = false;
};

int run_execute(const ExecuteArgs& a) {
  std::ifstream in(a.model);
  if (!in) {
    std::cerr << "verbd execute: cannot open the model file " << a.model << "\n";
    return 1;
  }
  const auto j = nlohmann::json::parse(in, nullptr, false);
  if (!j.is_object() || j.value("format", "") != "verbd.verb-model/1") {
    std::cerr << "verbd execute: " << a.model << ": not a verb model (\"format\": \"verbd.verb-model/1\")\n";
    return 1;
  }
  if (j.value("verb", "") != a.verb) {
    std::cerr << "verbd execute: " << a.model << " is a model of '" << j.value("verb", "") << "', not '" << a.verb << "'\n";
    return 2;
  }
  const std::string kind = j.value("kind", "");
  const bool ml_model = parse_teach_model(kind) == TeachModel::kMl;
  // The model's own planner unless --planner says otherwise (checked by the flag).
  const PlannerKind planner = !a.planner.empty()           ? *parse_planner(a.planner)
                              : ml_model ? PlannerKind::kMl : PlannerKind::kUct;
  if (planner == PlannerKind::kMl && !ml_model) {
    std::cerr << "verbd execute: --planner ml needs a model learned with --model ml; " << a.model
              << " is of kind '" << kind << "'\n";
    return 2;
  }
  if (planner == PlannerKind::kUct && ml_model) {
    std::cerr << "verbd execute: " << a.model << " is an ML model (kind 'ml'), which has no Verb FSM for UCT; "
              << "use --planner ml\n";
    return 2;
  }
  if (planner == PlannerKind::kMl && a.uct_flags) {
    std::cerr << "verbd execute: --iterations and --seed apply to --planner uct\n";
    return 2;
  }
  if (planner == PlannerKind::kUct && a.depth_flag) {
    std::cerr << "verbd execute: --depth applies to --planner ml\n";
    return 2;
  }
  SymbolTable symbols;
  Result<Vfsm> positive = Vfsm(), negative = Vfsm();
  Result<MlModel> ml = MlModel();
  if (planner == PlannerKind::kMl) {
    ml = j.contains("ml") ? MlModel::from_json(j.at("ml"), symbols)
                          : Result<MlModel>(Error{"an ML model file needs an \"ml\" member", "ml"});
  } else {
    positive = j.contains("positive") ? Vfsm::from_json(j.at("positive"), symbols)
                                      : Result<Vfsm>(Error{"a Verb FSM model file needs a \"positive\" member", "positive"});
    if (j.contains("negative")) negative = Vfsm::from_json(j.at("negative"), symbols);
  }
  for (const Error* e : {positive ? nullptr : &positive.error(), negative ? nullptr : &negative.error(),
                         ml ? nullptr : &ml.error()}) {
    if (e) {
      std::cerr << "verbd execute: " << a.model << ": " << e->describe() << "\n";
      return 1;
    }
  }
  auto scenarios = sim::load_scenarios(a.scenarios);
  if (!scenarios) {
    std::cerr << "verbd execute: " << scenarios.error().describe() << "\n";
    return 1;
  }
  if (a.index >= scenarios->size()) {
    std::cerr << "verbd execute: --index " << a.index << " is out of range: " << a.scenarios << " has "
              << scenarios->size() << " scenarios\n";
    return 2;
  }
  const sim::Scenario& sc = (*scenarios)[a.index];
  const auto binding = sim::bind_roles(sc, a.verb);
  if (!binding) {
    std::cerr << "verbd execute: the scenario cannot bind the roles of " << a.verb << "\n";
    return 2;
  }
  PlannerOptions options;
  options.planner = planner;
  options.uct = a.execute;
  options.ml = a.ml;
  options.max_actions = a.max_actions;
  auto ex = execute_verb(sc, a.verb, *binding, {&*positive, &*negative, &*ml}, symbols, options);
  if (!ex) {
    std::cerr << "verbd execute: " << ex.error().describe() << "\n";
    return 1;
  }
  nlohmann::json actions = nlohmann::json::array();
  for (const auto& act : ex->trajectory.actions()) actions.push_back(act.str());
  nlohmann::json out = {{"verb", a.verb},
                        {"scenario", sc.source},
                        {"planner", std::string(planner_name(planner))},
                        {"label", label_name(ex->verdict.label)},
                        {"decided_step", ex->verdict.step},
                        {"accepted", ex->accepted},
                        {"violated", ex->violated},
                        {"actions", actions},
                        {"max_actions", ex->max_actions},
                        {"planning_seconds", ex->planning_seconds},
                        {"simulations", ex->simulations},
                        {"transitions", ex->transitions}};
  if (a.json) {
    out["trajectory"] = sim::trajectory_to_json(ex->trajectory, symbols);
    std::cout << out.dump() << "\n";
  } else {
    std::cout << a.verb << " on " << sc.source << ": " << out["label"].get<std::string>() << " after "
              << actions.size() << " of at most " << ex->max_actions << " actions, " << ex->planning_seconds << " s of planning\n";
  }
  return 0;
}

}  // namespace

void add_learn_execute(CLI::App& app, Runner& run) {
  auto la = std::make_shared<LearnArgs>();
  auto* learn = app.add_subcommand("learn", "Learn a verb's Verb FSM from the teacher demonstrations of a scenario file");
  learn->add_option("--verb", la->verb, "The verb")->required()->check(CLI::IsMember(kExperimentVerbs));
  learn->add_option("--scenarios", la->scenarios, "Teacher file (e.g. ../shared/data/teacher/ww2d/go.yaml)")->required();
  learn->add_option("--model", la->model, "sig, sig-paper (the paper's signature learner) or core (Verb FSMs), or ml (the Kollar maximum-likelihood baseline)")
      ->capture_default_str()
      ->check(CLI::IsMember(kTeachModels));
  learn->add_option("--fraction", la->fraction, "sig: token fraction")->capture_default_str()->check(CLI::Range(0.0, 1.0));
  learn->add_option("--out", la->out, "Model file to write (JSON)")->required();
  learn->add_option("--dot", la->dot, "Also write the Verb FSMs as Graphviz DOT to this file (not for ml)");
  learn->callback([la, &run] { run = [la] { return run_learn(*la); }; });

  auto ea = std::make_shared<ExecuteArgs>();
  auto* exec = app.add_subcommand(
      "execute", "Execute a learned verb on one scenario with UCT (or the ML look-ahead) and label the result");
  exec->add_option("--verb", ea->verb, "The verb")->required()->check(CLI::IsMember(kExperimentVerbs));
  exec->add_option("--model", ea->model, "Model file written by verbd learn")->required();
  exec->add_option("--scenarios", ea->scenarios, "Scenario file (teacher YAML)")->required();
  exec->add_option("--index", ea->index, "Scenario index in the file (0-based)")->capture_default_str();
  exec->add_option("--planner", ea->planner,
                   "Planner: uct (sig/core models) or ml (ml models); default: by the model's kind")
      ->check(CLI::IsMember(kPlannerNames));
  auto* iterations = exec->add_option("--iterations", ea->execute.uct.iterations, "UCT simulations per decision")
      ->capture_default_str()->check(CLI::PositiveNumber);
  exec->add_option("--threads", ea->execute.uct.threads,
                   "Planner threads (root-parallel UCT; ml: the 9 first actions' subtrees)")
      ->capture_default_str()->check(CLI::Range(1, 64));
  auto* seed = exec->add_option("--seed", ea->execute.uct.seed, "UCT seed")->capture_default_str();
  auto* depth = exec->add_option("--depth", ea->ml.depth, "ml: look-ahead depth (9^depth leaves per decision)")
      ->capture_default_str()->check(CLI::Range(1, 6));
  exec->add_option("--max-actions", ea->max_actions, "Actions at most (default: the scene's horizon, see README)")
      ->check(CLI::PositiveNumber);
  exec->add_flag("--json", ea->json, "Print one JSON object with the trajectory");
  exec->callback([ea, &run, iterations, seed, depth] {
    ea->uct_flags = iterations->count() > 0 || seed->count() > 0;
    ea->depth_flag = depth->count() > 0;
    ea->ml.threads = ea->execute.uct.threads;
    run = [ea] { return run_execute(*ea); };
  });
}

}  // namespace verbd::cli
