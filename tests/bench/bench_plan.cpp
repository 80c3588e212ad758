// Planning benchmarks (issue 6 §6) on a generated go scenario (seed 1,
// index 0; no data needed), with models learned from the teacher's
// demonstrations of 8 generated go scenarios (seed 5):
//   BM_UctDecision/T     one UCT decision from the start (500 simulations,
//                        the execution defaults), T root-parallel threads
//   BM_UctDecisionMachineNodes/N  BM_UctDecision (1 thread) with a machine
//                        that also holds a branch of N nodes whose labels
//                        never hold: how a decision's cost grows with the
//                        size of the machine rather than with its active runs
//   BM_UctEpisode        one whole UCT execution (up to 30 actions)
//   BM_UctEpisodeHard/V  one whole UCT execution of verb V (0 go, 1 go_via,
//                        2 follow, 3 intercept, 4 avoid, 5 meet) on the hard
//                        family's scenario 0 (seed 5) with the scene's
//                        horizon, as execute-eval runs it, the model learned
//                        from the teacher on that family's scenarios 1–8:
//                        issue #18's planning target is at most 1 s of CPU
//                        per episode (the CPU column); the label says how
//                        the episode ended and after how many actions
//   BM_MlDecision/D/T    one ML look-ahead decision of depth D from the start
//                        (9^D leaves), T threads
//   BM_MlEpisode         one whole ML execution at the paper's depth 4
// Counters (rates per second of wall time): decisions/s, transitions/s
// (simulated world steps: UCT tree and rollout steps, ML look-ahead steps),
// simulations/s (UCT simulations) or leaves/s (ML look-ahead leaves).
// Run: build-sim/tests/bench/bench_plan
#include <benchmark/benchmark.h>

#include "bench/tuned_main.h"

#include <map>
#include <nlohmann/json.hpp>
#include <memory>
#include <string>

#include "core/plan/execute.h"
#include "core/plan/ml_planner.h"
#include "core/plan/verb_mdp.h"
#include "core/recognize/recognizer.h"
#include "core/sim/generator.h"
#include "core/teach/demonstrations.h"
#include "core/teach/recognize_eval.h"
#include "support/go_demonstrations.h"

namespace verbd {
namespace {

struct GoSetup {
  SymbolTable symbols;
  Vfsm positive;
  MlModel ml;
  sim::Scenario scenario;
  RoleBinding binding;
  GoSetup() {
    sim::init_physics();
    const std::vector<Pmts> lifted = testing::lifted_go_demonstrations(symbols);
    positive = learn_vfsm(VfsmKind::kSignature, lifted, symbols);
    ml = MlModel::fit(lifted);
    scenario = sim::generate_scenario("go", 1, 0).value();
    binding = *sim::bind_roles(scenario, "go");
  }
};

const GoSetup& setup() {
  static const GoSetup s;
  return s;
}

void rates(benchmark::State& state, double decisions, double transitions, const char* unit, double units) {
  using C = benchmark::Counter;
  state.counters["decisions/s"] = C(decisions, C::kIsRate);
  state.counters["transitions/s"] = C(transitions, C::kIsRate);
  state.counters[unit] = C(units, C::kIsRate);
}

// One UCT decision from the start of the go scenario per iteration, with
// `positive` as the verb's machine and `threads` root-parallel threads.
void uct_decisions(benchmark::State& state, const Vfsm& positive, SymbolTable symbols, std::int32_t threads) {
  const GoSetup& g = setup();
  const sim::Scene scene = sim::make_scene(g.scenario).value();
  const sim::RelationExtractor extractor(scene.objects, symbols);
  const VerbMdp mdp(scene, extractor, g.binding, positive, nullptr, symbols, 30);
  UctOptions o = execution_uct_defaults();
  o.threads = threads;
  const VerbMdp::State start = mdp.initial();
  double decisions = 0, transitions = 0, simulations = 0;
  for (auto _ : state) {
    Uct<VerbMdp> uct(mdp, o);  // a fresh tree: no reuse between decisions
    const Decision d = uct.decide(start, 30);
    benchmark::DoNotOptimize(d.action);
    decisions += 1;
    transitions += static_cast<double>(d.transitions);
    simulations += static_cast<double>(d.simulations);
  }
  rates(state, decisions, transitions, "simulations/s", simulations);
}

void BM_UctDecision(benchmark::State& state) {
  uct_decisions(state, setup().positive, setup().symbols, static_cast<std::int32_t>(state.range(0)));
}
BENCHMARK(BM_UctDecision)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

// `machine` with a chain of `extra` more nodes from the start, each edge
// labelled with a proposition of its own that no scene holds (a large
// learned machine whose other branches the episode never enters).
Vfsm with_dead_branch(const Vfsm& machine, std::size_t extra, SymbolTable& symbols) {
  nlohmann::json j = machine.to_json(symbols);
  const std::size_t first = j["nodes"].get<std::size_t>();
  j["nodes"] = first + extra;
  for (std::size_t k = 0; k < extra; ++k) {
    const std::size_t from = k == 0 ? std::size_t{Vfsm::kStart} : first + k - 1;
    j["edges"].push_back({{"from", from}, {"to", first + k}, {"label", {"Chain" + std::to_string(k) + "(agent)"}}});
  }
  if (extra > 0) j["terminal"].push_back(first + extra - 1);
  return Vfsm::from_json(j, symbols).value();
}

void BM_UctDecisionMachineNodes(benchmark::State& state) {
  SymbolTable symbols = setup().symbols;
  const Vfsm positive = with_dead_branch(setup().positive, static_cast<std::size_t>(state.range(0)), symbols);
  uct_decisions(state, positive, symbols, 1);
}
BENCHMARK(BM_UctDecisionMachineNodes)
    ->Arg(0)->Arg(1000)->Arg(10000)->Arg(50000)->ArgName("nodes")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_UctEpisode(benchmark::State& state) {
  const GoSetup& g = setup();
  double decisions = 0, transitions = 0, simulations = 0;
  for (auto _ : state) {
    SymbolTable symbols = g.symbols;
    auto ex = execute(g.scenario, "go", g.binding, g.positive, nullptr, symbols, ExecuteOptions{});
    if (!ex) {
      state.SkipWithError(ex.error().describe().c_str());
      return;
    }
    decisions += static_cast<double>(ex->trajectory.steps.size() - 1);
    transitions += static_cast<double>(ex->transitions);
    simulations += static_cast<double>(ex->simulations);
  }
  rates(state, decisions, transitions, "simulations/s", simulations);
}
BENCHMARK(BM_UctEpisode)->Unit(benchmark::kMillisecond)->UseRealTime();

// The hard family's scenarios 0–8 of one verb (seed 5): 1–8 teach, 0 is run.
struct HardSetup {
  SymbolTable symbols;
  Vfsm positive;
  sim::Scenario scenario;
  RoleBinding binding;
  explicit HardSetup(const std::string& verb) {
    sim::init_physics();
    auto demos = teacher_demonstrations("generated", {verb}, symbols, 9, 5, sim::ScenarioFamily::kHard).value();
    const auto& all = demos.by_verb.at(verb);
    std::vector<Pmts> lifted;
    for (std::size_t k = 1; k < all.size(); ++k) {
      lifted.push_back(lift_trace(all[k].trace, *sim::bind_roles(all[k].scenario, verb), symbols));
    }
    positive = learn_vfsm(VfsmKind::kSignature, lifted, symbols);
    scenario = all[0].scenario;
    binding = *sim::bind_roles(scenario, verb);
  }
};

const std::vector<std::string> kHardVerbs = {"go", "go_via", "follow", "intercept", "avoid", "meet"};

void BM_UctEpisodeHard(benchmark::State& state) {
  const std::string& verb = kHardVerbs[static_cast<std::size_t>(state.range(0))];
  static std::map<std::string, std::unique_ptr<HardSetup>> setups;
  auto& setup = setups[verb];
  if (!setup) setup = std::make_unique<HardSetup>(verb);
  double decisions = 0, transitions = 0, simulations = 0;
  std::string label;
  for (auto _ : state) {
    SymbolTable symbols = setup->symbols;
    PlannerOptions o;  // UCT, the execution defaults, the scene's horizon
    auto ex = execute_verb(setup->scenario, verb, setup->binding, {&setup->positive, nullptr, nullptr}, symbols, o);
    if (!ex) {
      state.SkipWithError(ex.error().describe().c_str());
      return;
    }
    decisions += static_cast<double>(ex->trajectory.steps.size() - 1);
    transitions += static_cast<double>(ex->transitions);
    simulations += static_cast<double>(ex->simulations);
    label = verb + ": " + label_name(ex->verdict.label) + " after " + std::to_string(ex->trajectory.steps.size() - 1) +
            " of " + std::to_string(ex->max_actions) + " actions";
  }
  state.SetLabel(label);
  rates(state, decisions, transitions, "simulations/s", simulations);
}
BENCHMARK(BM_UctEpisodeHard)->DenseRange(0, 5)->ArgName("verb")->Unit(benchmark::kMillisecond)->UseRealTime();

// One decision: an execution of one action (the decision, then the executed
// step and the label, which are negligible beside 9^D simulated leaves).
void BM_MlDecision(benchmark::State& state) {
  const GoSetup& g = setup();
  MlPlanOptions o;
  o.depth = static_cast<std::int32_t>(state.range(0));
  o.threads = static_cast<std::int32_t>(state.range(1));
  // The look-ahead has depth min(depth, actions left): allow `depth` actions
  // so the decision sees the whole depth, and cancel after the first.
  o.max_actions = o.depth;
  SymbolTable symbols = g.symbols;
  double decisions = 0, transitions = 0, leaves = 0;
  for (auto _ : state) {
    std::atomic<bool> cancel{false};
    auto ex = execute_ml(g.scenario, "go", g.binding, g.ml, symbols, o, &cancel,
                         [&](std::int32_t, std::int32_t) { cancel = true; });
    if (!ex) {
      state.SkipWithError(ex.error().describe().c_str());
      return;
    }
    decisions += 1;
    transitions += static_cast<double>(ex->transitions);
    leaves += static_cast<double>(ex->simulations);
  }
  rates(state, decisions, transitions, "leaves/s", leaves);
}
BENCHMARK(BM_MlDecision)
    ->Args({3, 1})
    ->Args({4, 1})
    ->Args({4, 2})
    ->ArgNames({"depth", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_MlEpisode(benchmark::State& state) {
  const GoSetup& g = setup();
  double decisions = 0, transitions = 0, leaves = 0;
  for (auto _ : state) {
    SymbolTable symbols = g.symbols;
    auto ex = execute_ml(g.scenario, "go", g.binding, g.ml, symbols, MlPlanOptions{});
    if (!ex) {
      state.SkipWithError(ex.error().describe().c_str());
      return;
    }
    // The executed actions, and the final look-ahead that found no
    // improvement when the planner stopped by itself.
    const auto actions = static_cast<double>(ex->trajectory.steps.size() - 1);
    decisions += actions < 30 ? actions + 1 : actions;
    transitions += static_cast<double>(ex->transitions);
    leaves += static_cast<double>(ex->simulations);
  }
  rates(state, decisions, transitions, "leaves/s", leaves);
}
BENCHMARK(BM_MlEpisode)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(2);

}  // namespace
}  // namespace verbd

int main(int argc, char** argv) { return verbd::bench::tuned_main(argc, argv); }
