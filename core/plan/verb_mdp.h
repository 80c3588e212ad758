// Executing a verb (DESIGN.md §3): the combined MDP whose state is the WW2D
// world together with the active node sets of the verb's positive and
// negative Verb FSMs, planned over with UCT (uct.h).
//
// Actions are the agent's 9 actions; a transition rebuilds the world from
// its snapshot, runs one action (sim::advance), extracts the relational
// state, lifts it to role names and feeds it to the recognizer. Cost: 0 and
// terminal when the positive machine accepts; `violation_cost` and terminal
// when the negative one reaches its terminal; 1 otherwise. The potential for
// shaping is the machines' distance to acceptance h (capped at the
// positive machine's depth + 1 where acceptance is unreachable).
//
// Because planning and execution both step through sim::advance from
// snapshots, a planned step and the executed step are bit-identical.
//
// A VerbMdp is immutable after construction and its const methods are
// thread-safe (root-parallel UCT calls them from several threads); it keeps
// references to the scene, extractor and machines, which must outlive it.
// Construction interns the lifted propositions into the symbol table: make
// it before planning threads start.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/learn/vfsm.h"
#include "core/plan/uct.h"
#include "core/recognize/recognizer.h"
#include "core/sim/trajectory.h"
#include "core/sim/validators.h"
#include "core/sim/world.h"

namespace verbd {

class VerbMdp {
 public:
  struct State {
    sim::WorldSnapshot world;
    std::vector<sim::ObjectState> objects;  // of `world`, for the Distance relations
    verbd::State grounded;                  // the relational state with object names
    StreamingRecognizer recognizer;
    std::int32_t steps = 0;
  };

  VerbMdp(const sim::Scene& scene, const sim::RelationExtractor& extractor, const RoleBinding& binding,
          const Vfsm& positive, const Vfsm* negative, SymbolTable& symbols, double violation_cost);

  State initial() const;
  int actions() const { return 9; }
  MdpStep<State> step(const State& s, int action) const;
  std::uint64_t key(const State& s) const;
  double potential(const State& s) const;

 private:
  verbd::State lift(const verbd::State& grounded) const;

  const sim::Scene& scene_;
  const sim::RelationExtractor& extractor_;
  const Vfsm& positive_;
  const Vfsm* negative_;
  std::vector<PropId> lifted_;  // grounded id → lifted id
  double violation_cost_;
  double unreachable_h_;
};

// The planner settings execution uses unless told otherwise: 500
// simulations per decision (the paper's), random rollouts of 10 actions
// below the tree, and an exploration constant matched to the cost scale
// (shaped step costs near 1, discounted returns near 10). Measured on the
// original go scenarios: 12/12 successes, 0.06 s of planning per episode.
inline UctOptions execution_uct_defaults() {
  UctOptions o;
  o.iterations = 500;
  o.rollout_depth = 10;
  o.exploration = 5.0;
  return o;
}

struct ExecuteOptions {
  UctOptions uct = execution_uct_defaults();
  std::int32_t max_actions = 30;
  double violation_cost = 30;
  // Called with each executed step (its action, object states and relational
  // state), before the progress callback; may be empty.
  std::function<void(const sim::TrajectoryStep&)> on_step;
};

struct Execution {
  sim::Trajectory trajectory;  // grounded: step 0 is the start
  sim::Verdict verdict;        // the validator's label of the trajectory
  bool accepted = false;       // the positive machine accepted
  bool violated = false;       // the negative machine reached its terminal
  bool cancelled = false;
  double planning_seconds = 0;
  std::int64_t simulations = 0;
  std::int64_t transitions = 0;
};

// Called after each executed action: (actions done, max_actions).
using ExecutionProgress = std::function<void(std::int32_t, std::int32_t)>;

// Runs the agent of `scenario` for up to options.max_actions actions, each
// chosen by UCT, stopping early on acceptance or violation; then labels the
// trajectory with the verb's validator. `binding` maps the verb's roles to
// the scenario's objects (role → object). A verb WW2D has no validator for
// (not in sim::verbs()) is planned all the same; its verdict stays neither.
// Errors for an invalid scenario or a binding that names unknown objects.
Result<Execution> execute(const sim::Scenario& scenario, const std::string& verb,
                          const RoleBinding& binding, const Vfsm& positive, const Vfsm* negative,
                          SymbolTable& symbols, const ExecuteOptions& options,
                          const std::atomic<bool>* cancel = nullptr,
                          const ExecutionProgress& progress = {});

// The end of an execution, for every planner: labels `ex` with the verb's
// validator (a verb WW2D has no validator for keeps the verdict neither) and
// sets its planning time since `start`.
Status finish_execution(Execution& ex, const std::string& verb, const RoleBinding& binding,
                        const SymbolTable& symbols, std::chrono::steady_clock::time_point start);

}  // namespace verbd
