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
// When the positive machine carries stage stats (Vfsm::with_stage_stats),
// the planner also reads:
//  - the current stage's (the active non-terminal node nearest to
//    acceptance) hints, the propositions its demonstrations held in at least
//    kStageHintShare of its steps: the potential adds stage_hint_weight
//    times the share of them the state lacks. Inside a stage h is flat; the
//    hints break the tie ("approach the place", where avoid's machine only
//    says "be at the place"). A hint that the distance between two objects
//    decreases is lacking by the share of their gap (centre distance less
//    both radii) at the stage's entry still open, in [0, 1], not by whether
//    the last step shrank it: a fast approach lacks less than a slow one
//    (see distance_hint_share). The entry, not the episode's start: a stage
//    entered farther away than the start (a waypoint behind the robot, the
//    place ahead) would otherwise find its hint at 1, flat.
//  - the forbidden contacts, the Collision propositions between two roles
//    that no stage's demonstrations held and no edge asks for: touching one
//    is a violation (cost and terminal) — "never the enemy" — what positive
//    demonstrations say by never doing it. A contact the episode's first
//    state holds is its scene (a waypoint lying on the place) and is not
//    forbidden.
//  - the contact orders (Vfsm::with_contact_orders): b holding while a has
//    not held yet (nor holds now) is a violation — "not the place before
//    the waypoint".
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

inline constexpr double kStageHintShare = 0.5;
// A distance-decrease hint is measured by its gap only when the gap at the
// stage's entry is at least this (metres); a pair that enters it touching
// keeps the 0/1 hint.
inline constexpr double kMinHintGap = 0.05;

// How much of a distance-decrease hint a state lacks: the share of the gap
// at the stage's entry still open, gap / entry_gap clamped to [0, 1] (1: no
// closer than at the entry, 0: touching).
double distance_hint_share(double gap, double entry_gap);

class VerbMdp {
 public:
  struct State {
    sim::WorldSnapshot world;
    std::vector<sim::ObjectState> objects;  // of `world`, for the Distance relations
    verbd::State grounded;                  // the relational state with object names
    verbd::State lifted;                    // the same with role names, as the machines see it
    StreamingRecognizer recognizer;
    std::int32_t steps = 0;
    std::uint64_t earlier_seen = 0;  // bit k: the k-th "earlier" contact of an order has held
    NodeId stage = 0;  // stage() of this state
    // Per hint of `stage`, the gap it measures when the episode entered the
    // stage (0 for a 0/1 hint); empty in the stage the episode starts in,
    // whose gaps are the scene's (Hint::start_gap): no copy per step there.
    std::vector<double> entry_gaps = {};
    double potential = 0;            // h(s), computed once when the state is made
  };

  VerbMdp(const sim::Scene& scene, const sim::RelationExtractor& extractor, const RoleBinding& binding,
          const Vfsm& positive, const Vfsm* negative, SymbolTable& symbols, double violation_cost,
          double stage_hint_weight = 0, bool forbid_unseen_contacts = false);

  State initial() const;
  int actions() const { return 9; }
  MdpStep<State> step(const State& s, int action) const;
  std::uint64_t key(const State& s) const;
  double potential(const State& s) const { return s.potential; }
  // The state makes a forbidden contact (see above): a violation.
  bool forbidden(const State& s) const;

 private:
  verbd::State lift(const verbd::State& grounded) const;
  NodeId stage(const State& s) const;  // the active non-terminal positive node nearest to acceptance
  double compute_potential(const State& s) const;  // needs s.lifted, s.recognizer, s.stage, s.entry_gaps
  // Sets s.stage and s.entry_gaps from s.recognizer and s.objects, after
  // `before` (none: the episode's start).
  void enter_stage(State& s, const State* before) const;
  // Centre distance less both radii of scene objects a and b.
  double gap(const std::vector<sim::ObjectState>& objects, std::int32_t a, std::int32_t b) const;
  // `before` with the bits of the "earlier" contacts `lifted` holds.
  std::uint64_t earlier_seen(const verbd::State& lifted, std::uint64_t before) const;

  const sim::Scene& scene_;
  const sim::RelationExtractor& extractor_;
  const Vfsm& positive_;
  const Vfsm* negative_;
  std::vector<PropId> lifted_;  // grounded id → lifted id
  double violation_cost_;
  double stage_hint_weight_;
  double unreachable_h_;
  // From the positive machine's stage stats: per node its hints
  // (propositions held in at least kStageHintShare of the stage's steps),
  // and the forbidden contacts (Collision propositions between two roles no
  // stage held and no edge asks for).
  // A hint; a distance-decrease hint also names its objects a and b (scene
  // indices) and carries their gap in the scene's first state.
  struct Hint {
    PropId prop = 0;
    std::int32_t a = -1, b = -1;  // -1: a 0/1 hint
    double start_gap = 0;
  };
  std::vector<std::vector<Hint>> hints_;
  std::vector<PropId> forbidden_;
  // The positive machine's contact orders (a before b) as (bit of a, b); at
  // most 64 distinct a's are kept.
  std::vector<PropId> earlier_;
  std::vector<std::pair<std::uint32_t, PropId>> orders_;
};

// The planner settings execution uses unless told otherwise: 500
// simulations per decision (the paper's), rollouts of 10 actions below the
// tree that hold their action with probability 0.8 (uniform ones barely
// leave the spot), and an exploration constant matched to the cost scale
// (shaped step costs near 1, discounted returns near 10), chosen with
// `verbd execute-eval` on the original scenarios.
inline UctOptions execution_uct_defaults() {
  UctOptions o;
  o.iterations = 500;
  o.rollout_depth = 10;
  o.rollout_repeat = 0.8;
  o.exploration = 5.0;
  return o;
}

struct ExecuteOptions {
  UctOptions uct = execution_uct_defaults();
  std::int32_t max_actions = 30;
  double violation_cost = 30;
  // The weight of the missing share of the stage's hints in the potential
  // (0: h alone). Up to 1, a stage's hints never outweigh one stage of h.
  // 1: a machine learned as contacts has few stages (intercept's is "touch
  // the enemy"), so the hints carry the shaping of the approach — closing
  // on and facing the enemy — and a lower weight lets the enemy win the race
  // to the place.
  double stage_hint_weight = 1.0;
  // Touching a contact no demonstration made, or out of the demonstrations'
  // contact order, is a violation (see VerbMdp).
  bool forbid_unseen_contacts = true;
  // Called with each executed step (its action, object states and relational
  // state), before the progress callback; may be empty.
  std::function<void(const sim::TrajectoryStep&)> on_step;
};

struct Execution {
  sim::Trajectory trajectory;  // grounded: step 0 is the start
  sim::Verdict verdict;        // the validator's label of the trajectory
  bool accepted = false;       // the positive machine accepted
  bool violated = false;       // the negative machine reached its terminal, or a forbidden contact
  bool cancelled = false;
  std::int32_t max_actions = 0;  // the horizon it ran with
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
