// `verbd simulate` and `verbd scenarios generate`: the WW2D simulator, the
// validators and the scripted teacher on the command line.
#include <algorithm>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/sim/generator.h"
#include "core/sim/scenario_yaml.h"
#include "core/sim/teacher.h"
#include "core/sim/tracks.h"
#include "core/sim/trajectory.h"
#include "core/sim/validators.h"
#include "server/commands.h"

namespace verbd::cli {

namespace {

using namespace verbd::sim;

struct SimulateArgs {
  std::string scenarios;
  std::size_t index = 0;
  bool all = false;
  std::string actions;
  bool teacher = false;
  bool replay = false;
  std::string verb;
  bool json = false;
  bool demonstration = false;  // print a POST /v1/verbs/{verb}/demonstrations body
  std::string scenario_ref;    // its "scenario" (default: the scenario's source)
  std::size_t max_actions = kTeacherMaxActions;
};

// "person 1000,person 0010" or "1000,0010" (then for the controlled agent).
Result<std::vector<Action>> parse_action_list(const std::string& text) {
  std::vector<Action> out;
  std::stringstream items(text);
  std::size_t i = 0;
  for (std::string item; std::getline(items, item, ','); ++i) {
    std::stringstream words(item);
    std::vector<std::string> tokens;
    for (std::string w; words >> w;) tokens.push_back(w);
    if (tokens.empty()) continue;
    auto action = parse_action(tokens.back());
    if (!action || tokens.size() > 2) {
      return Error{action ? "expected 'agent FLRB' or 'FLRB', got '" + item + "'" : action.error().message,
                   "--actions[" + std::to_string(i) + "]"};
    }
    out.push_back(*action);
  }
  return out;
}

struct Run {
  Trajectory trajectory;
  std::vector<std::pair<std::string, Verdict>> labels;
};

// Runs one scenario: the given actions, its own actions, or the teacher.
Result<Run> run_one(const Scenario& s, const SimulateArgs& args, const std::vector<Action>* actions,
                    SymbolTable& symbols) {
  auto scene = make_scene(s);
  if (!scene) return Error{scene.error().message, s.source + ": " + scene.error().where};
  const RelationExtractor extractor(scene->objects, symbols);
  Run run;
  if (args.teacher) {
    const std::string verb = args.verb.empty() ? s.verb : args.verb;
    if (verb.empty()) return Error{"--teacher needs --verb (the scenario names none)", s.source};
    const auto binding = bind_roles(s, verb);
    if (!binding) return Error{"the scenario has no objects for the roles of " + verb, s.source};
    auto t = demonstrate(*scene, verb, *binding, extractor, args.max_actions);
    if (!t) return t.error();
    run.trajectory = std::move(t).value();
  } else {
    std::vector<Action> own;
    if (actions == nullptr) {
      for (const ScriptedAction& a : s.actions) own.push_back(a.action);
      actions = &own;
    }
    run.trajectory = replay(*scene, extractor, *actions);
  }
  run.labels = validate_all(s, run.trajectory.states(), symbols);
  return run;
}

void print_text(const Scenario& s, const Run& run, const SymbolTable& symbols) {
  std::cout << s.source << "\n";
  for (std::size_t k = 0; k < run.trajectory.steps.size(); ++k) {
    const TrajectoryStep& step = run.trajectory.steps[k];
    std::cout << "step " << k << "  " << (k == 0 ? "----" : step.action.str()) << "  ";
    for (std::size_t i = 0; i < step.objects.size(); ++i) {
      const ObjectState& o = step.objects[i];
      char buf[128];
      std::snprintf(buf, sizeof buf, "%s(%.3f,%.3f,%.3f) ", run.trajectory.objects[i].name.c_str(), o.x, o.y,
                    o.heading);
      std::cout << buf;
    }
    std::cout << "\n   ";
    for (PropId p : step.state.props()) std::cout << " " << symbols.name(p);
    std::cout << "\n";
  }
  std::cout << "labels:";
  for (const auto& [verb, v] : run.labels) std::cout << " " << verb << "=" << label_name(v.label) << "@" << v.step;
  std::cout << "\n";
}

// The run as the body of POST /v1/verbs/{verb}/demonstrations: a teacher
// demonstration of the verb, labelled by the verb's validator, bound from
// the scenario's layout, its trace the object tracks of every step.
int print_demonstration(const Scenario& s, const Run& run, const SimulateArgs& args) {
  const std::string verb = args.verb.empty() ? s.verb : args.verb;
  const auto binding = find_verb(verb) ? bind_roles(s, verb) : std::nullopt;
  if (!binding) {
    std::cerr << "verbd simulate: --demonstration needs a WW2D verb whose roles the scenario binds (--verb; "
              << (verb.empty() ? std::string("the scenario names none") : "'" + verb + "' cannot be bound") << ")\n";
    return 2;
  }
  auto label = std::find_if(run.labels.begin(), run.labels.end(), [&](const auto& l) { return l.first == verb; });
  nlohmann::json b = nlohmann::json::object();
  for (const auto& [role, object] : *binding) b[role] = object;
  const nlohmann::json body = {{"source", "teacher"},
                               {"label", label == run.labels.end() ? nlohmann::json(nullptr)
                                                                   : nlohmann::json(label_name(label->second.label))},
                               {"binding", b},
                               {"scenario", args.scenario_ref.empty() ? s.source : args.scenario_ref},
                               {"trace", {{"tracks", tracks_to_json(run.trajectory.tracks())}}}};
  std::cout << body.dump() << "\n";
  return 0;
}

int run_simulate(const SimulateArgs& args) {
  if (static_cast<int>(!args.actions.empty()) + args.teacher + args.replay > 1) {
    std::cerr << "verbd simulate: choose one of --actions, --teacher, --replay\n";
    return 2;
  }
  auto loaded = load_scenarios(args.scenarios);
  if (!loaded) {
    std::cerr << "verbd simulate: " << loaded.error().describe() << "\n";
    return 1;
  }
  const std::vector<Scenario>& scenarios = *loaded;
  for (const Scenario& s : scenarios) {
    for (const std::string& w : s.warnings) std::cerr << "verbd simulate: warning: " << w << "\n";
  }
  init_physics();
  if (args.all) {
    if (args.verb.empty() || find_verb(args.verb) == nullptr || !args.actions.empty()) {
      std::cerr << "verbd simulate: --all needs --verb V (go, go_via, follow, intercept, avoid, meet) and "
                   "--teacher or --replay\n";
      return 2;
    }
    std::map<std::string, int> counts = {{"success", 0}, {"violation", 0}, {"neither", 0}};
    nlohmann::json others = nlohmann::json::array();
    for (const Scenario& s : scenarios) {
      SymbolTable symbols;
      auto run = run_one(s, args, nullptr, symbols);
      if (!run) {
        std::cerr << "verbd simulate: " << run.error().describe() << "\n";
        return 1;
      }
      const auto binding = bind_roles(s, args.verb);
      if (!binding) {
        std::cerr << "verbd simulate: " << s.source << ": no objects for the roles of " << args.verb << "\n";
        return 1;
      }
      auto v = validate(args.verb, run->trajectory.states(), symbols, *binding);
      if (!v) {
        std::cerr << "verbd simulate: " << v.error().describe() << "\n";
        return 1;
      }
      ++counts[label_name(v->label)];
      if (v->label != Label::kSuccess) {
        others.push_back({{"scenario", s.source}, {"label", label_name(v->label)}, {"step", v->step}});
      }
      if (!args.json) std::cout << s.source << " " << label_name(v->label) << "@" << v->step << "\n";
    }
    const nlohmann::json summary = {{"verb", args.verb},
                                    {"scenarios", scenarios.size()},
                                    {"labels", counts},
                                    {"not_success", others}};
    if (args.json) {
      std::cout << summary.dump() << "\n";
    } else {
      std::cout << args.verb << ": " << scenarios.size() << " scenarios, " << counts["success"] << " success, "
                << counts["violation"] << " violation, " << counts["neither"] << " neither\n";
    }
    return 0;
  }
  if (args.index >= scenarios.size()) {
    std::cerr << "verbd simulate: --index " << args.index << " is out of range: " << args.scenarios << " has "
              << scenarios.size() << " scenarios (0-based)\n";
    return 2;
  }
  std::vector<Action> given;
  if (!args.actions.empty()) {
    auto parsed = parse_action_list(args.actions);
    if (!parsed) {
      std::cerr << "verbd simulate: " << parsed.error().describe() << "\n";
      return 2;
    }
    given = std::move(parsed).value();
  }
  const Scenario& s = scenarios[args.index];
  SymbolTable symbols;
  auto run = run_one(s, args, args.actions.empty() ? nullptr : &given, symbols);
  if (!run) {
    std::cerr << "verbd simulate: " << run.error().describe() << "\n";
    return 1;
  }
  if (args.demonstration) return print_demonstration(s, *run, args);
  if (!args.json) {
    print_text(s, *run, symbols);
    return 0;
  }
  nlohmann::json labels = nlohmann::json::object(), steps = nlohmann::json::object();
  for (const auto& [verb, v] : run->labels) {
    labels[verb] = label_name(v.label);
    steps[verb] = v.step;
  }
  const nlohmann::json out = {{"scenario", s.source},
                              {"verb", s.verb},
                              {"warnings", s.warnings},
                              {"trajectory", trajectory_to_json(run->trajectory, symbols)},
                              {"labels", labels},
                              {"decided_at", steps}};
  std::cout << out.dump() << "\n";
  return 0;
}

struct GenerateArgs {
  std::string verb;
  std::size_t count = 10;
  std::uint64_t seed = 1;
  std::string out;
  std::string actions = "teacher";
  std::string family = "teacher";
};

int run_generate(const GenerateArgs& args) {
  auto scenarios = generate_scenarios(args.verb, args.count, args.seed, *parse_family(args.family));
  if (!scenarios) {
    std::cerr << "verbd scenarios generate: " << scenarios.error().describe() << "\n";
    return 2;
  }
  if (args.actions == "teacher") {
    init_physics();
    for (Scenario& s : *scenarios) {
      auto scene = make_scene(s);
      if (!scene) {
        std::cerr << "verbd scenarios generate: " << scene.error().describe() << "\n";
        return 1;
      }
      SymbolTable symbols;
      const RelationExtractor extractor(scene->objects, symbols);
      auto t = demonstrate(*scene, args.verb, *bind_roles(s, args.verb), extractor);
      if (!t) {
        std::cerr << "verbd scenarios generate: " << t.error().describe() << "\n";
        return 1;
      }
      for (const Action a : t->actions()) s.actions.push_back({scene->objects[scene->actor].name, a});
    }
  }
  const std::string yaml = scenarios_to_yaml(*scenarios);
  if (args.out.empty()) {
    std::cout << yaml;
    return 0;
  }
  std::ofstream file(args.out, std::ios::binary | std::ios::trunc);
  if (!(file << yaml) || !file.flush()) {
    std::cerr << "verbd scenarios generate: cannot write " << args.out << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

void add_simulate(CLI::App& app, Runner& run) {
  auto args = std::make_shared<SimulateArgs>();
  auto* cmd = app.add_subcommand(
      "simulate",
      "Run Wubble World 2-D scenarios: print the trajectory (object states, relational states) and "
      "the validators' labels, or with --all a per-verb summary");
  cmd->add_option("--scenarios", args->scenarios, "Scenario YAML file (teacher format, '---'-separated)")
      ->required();
  auto* index = cmd->add_option("--index", args->index, "Scenario to run, 0-based")->capture_default_str();
  auto* all = cmd->add_flag("--all", args->all, "Run every scenario and print one summary (needs --verb)");
  index->excludes(all);
  auto* actions = cmd->add_option("--actions", args->actions,
                                  "Actions instead of the file's: \"person 1000,person 0010,…\" (F L R B bits)");
  auto* teacher = cmd->add_flag("--teacher", args->teacher, "Drive the agent with the scripted teacher policy");
  auto* replay = cmd->add_flag("--replay", args->replay, "Play the file's own action lists (the default)");
  actions->excludes(teacher)->excludes(replay);
  teacher->excludes(replay);
  cmd->add_option("--verb", args->verb,
                  "Verb for --teacher and --all (default: the file's verb): go, go_via, follow, intercept, "
                  "avoid, meet");
  cmd->add_option("--max-actions", args->max_actions, "Longest --teacher episode, in actions")
      ->capture_default_str();
  auto* json = cmd->add_flag("--json", args->json, "Print JSON instead of text");
  auto* demo = cmd->add_flag("--demonstration", args->demonstration,
                             "Print the run as a POST /v1/verbs/{verb}/demonstrations body: source teacher, "
                             "the validator's label, the binding from the layout, the object tracks as trace");
  demo->excludes(json)->excludes(all);
  cmd->add_option("--scenario-ref", args->scenario_ref,
                  "With --demonstration: its \"scenario\" (default: the scenario's source, file#index)")
      ->needs(demo);
  cmd->callback([args, &run] { run = [args] { return run_simulate(*args); }; });
}

void add_scenarios(CLI::App& app, Runner& run) {
  auto* cmd = app.add_subcommand("scenarios", "Scenario tools");
  cmd->require_subcommand(1);
  auto args = std::make_shared<GenerateArgs>();
  auto* gen = cmd->add_subcommand(
      "generate", "Write seeded random scenarios for a verb as YAML in the teacher-file format");
  gen->add_option("--verb", args->verb, "go, go_via, follow, intercept, avoid or meet")->required();
  gen->add_option("--count", args->count, "Number of scenarios")->capture_default_str();
  gen->add_option("--seed", args->seed, "Seed: the same seed gives the same scenarios")->capture_default_str();
  gen->add_option("--out", args->out, "Output file (default: standard output)");
  gen->add_option("--actions", args->actions,
                  "'teacher' writes the scripted teacher's demonstration as each scenario's actions; 'none' "
                  "writes none")
      ->capture_default_str()
      ->check(CLI::IsMember({"teacher", "none"}));
  gen->add_option("--family", args->family,
                  "'teacher': the teacher files' shape; 'hard': the whole room, ways up to 9 m, headings away "
                  "from the target, waypoints behind or beyond, enemies in the path")
      ->capture_default_str()
      ->check(CLI::IsMember(kFamilyNames));
  gen->callback([args, &run] { run = [args] { return run_generate(*args); }; });
}

}  // namespace verbd::cli
