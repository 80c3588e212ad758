// The teaching protocol (DESIGN.md §4, apprenticeship learning): a robot
// learns a verb from a teacher one scenario at a time. Each episode:
//  (1) the recognition test — from the second episode on, the scenario's
//      teacher demonstration (held out: not learned yet) plus 19
//      demonstrations of other verbs, against gold labels from the verb's
//      validator (recognize_eval.h, score_recognition);
//  (2) the robot executes the verb with its current model (30 actions);
//  (3) the validator labels the robot's trace: success → a positive
//      example, violation → a negative one, neither → dropped;
//  (4) the teacher's demonstration of the scenario is added as a positive.
// Steps (2)–(4) are the teaching step (teach_step), the unit the daemon's
// teaching endpoints run one at a time; VerbLearner holds the model state
// between steps.
//
// Models: `sig` (signature-pruned Verb FSM), `core` (core-path Verb FSM),
// `ml` (the maximum-likelihood baseline, MlModel + execute_ml). The Verb
// FSM kinds learn a positive machine from the positives and a negative one
// from the violations (the same learner), and plan with UCT over both. ML
// fits its Gaussians on the positives only (violations are kept but unused:
// the model has no negative part) and has no recognizer, so its episodes
// carry no precision/recall/F1.
//
// Episode 0: the model has learned nothing when the robot first acts. We
// execute it anyway with the empty model — for the Verb FSM kinds an empty
// positive machine (UCT without acceptance or shaping: a blind search), for
// ML a model without features — and record the label that gives: the
// robot's chance level before any teaching. There is no recognition test at
// episode 0 (no machine; the issue starts it at the second episode). So
// episode k is performed by a model that has learned k teacher
// demonstrations (plus the robot's own labelled traces); the paper's curve,
// which starts with one demonstration learned, is episodes 1…N−1, and the
// last episode is the paper's hold-one-out execution. learning_curve.h
// summarises both, with episode 0 reported separately.
//
// After the last episode (§2b) the final model is executed on generated
// scenarios that were never part of training — the honest measure of
// generalization.
//
// Determinism: a trajectory is a pure function of its inputs and options
// (single-threaded UCT gives the same result on any machine load; more UCT
// threads change the search, deterministically). Thread-safety: VerbLearner
// is not thread-safe; run_trajectory copies the symbol table and may run in
// parallel with other run_trajectory calls on the same const inputs.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/learn/ml_model.h"
#include "core/learn/vfsm.h"
#include "core/plan/execute.h"
#include "core/teach/demonstrations.h"
#include "core/teach/recognize_eval.h"
#include "core/teach/teach_model.h"

namespace verbd {

// What a labelled robot trace becomes.
enum class TraceUse : std::uint8_t { kPositive, kNegative, kDropped };
TraceUse trace_use(Label label);  // success → positive, violation → negative, neither → dropped

struct TeachingOptions {
  // UCT for sig/core. run_trajectory derives each episode's planner seed
  // from its own seed, so uct.seed is only used by teach_step callers.
  ExecuteOptions execute;        // (its max_actions is not read: see max_actions)
  MlPlanOptions ml;              // the ML planner (its max_actions is not read either)
  // The horizon of every execution; nullopt: each scene's (sim::scene_horizon).
  std::optional<std::int32_t> max_actions;
  double fraction = 0.8;         // the signature learner's token fraction
  std::int32_t negatives = 19;   // other verbs' demonstrations per recognition test
  std::vector<std::string> forbid_relations = {"Collision"};  // see RecognizeEvalOptions
  // §2b: generated scenarios the final model is executed on; 0: none.
  std::int32_t generalization = 50;
  // They are scenarios generalization_offset … offset+count−1 of the
  // generator's stream generalization_seed (sim/generator.h): pick an
  // offset past the training scenarios when those are generated with the
  // same seed, so the two sets are disjoint by construction.
  std::uint64_t generalization_seed = 1;
  std::uint64_t generalization_offset = 0;
  sim::ScenarioFamily generalization_family = sim::ScenarioFamily::kTeacher;
};

// The robot's model of one verb, between teaching steps: the lifted
// positive traces (teacher demonstrations and robot successes, uncollapsed)
// and negative traces (robot violations), and the model learned from them,
// rebuilt when an example is added.
class VerbLearner {
 public:
  VerbLearner(std::string verb, TeachModel model, double fraction = 0.8);

  const std::string& verb() const { return verb_; }
  TeachModel model() const { return model_; }
  bool empty() const { return positives_.empty(); }
  const std::vector<Pmts>& positives() const { return positives_; }
  const std::vector<Pmts>& negatives() const { return negatives_; }
  std::int32_t teacher_demonstrations() const { return teacher_; }

  // Adds a lifted trace as a positive (teacher demonstration or robot
  // success) and relearns; `symbols` is the table its ids belong to.
  void add_positive(Pmts lifted, bool from_teacher, const SymbolTable& symbols);
  // Adds a lifted robot violation (a negative example) and relearns.
  void add_negative(Pmts lifted, const SymbolTable& symbols);

  // The current machines (sig/core; empty machines before any example).
  const Vfsm& positive_machine() const { return positive_; }
  const Vfsm& negative_machine() const { return negative_; }
  const MlModel& ml_model() const { return ml_; }

  // Executes the verb on `scenario` with the current model: UCT over the
  // machines for sig/core, the look-ahead planner for ml (execute_verb,
  // core/plan/execute.h). Errors as execute_verb(). Interns into `symbols`.
  Result<Execution> perform(const sim::Scenario& scenario, const RoleBinding& binding, SymbolTable& symbols,
                            const TeachingOptions& options, const std::atomic<bool>* cancel = nullptr) const;

 private:
  void relearn(const SymbolTable& symbols);

  std::string verb_;
  TeachModel model_;
  double fraction_;
  std::vector<Pmts> positives_, negatives_;
  std::int32_t teacher_ = 0;
  Vfsm positive_, negative_;
  MlModel ml_;
};

// Step (3): adds a labelled robot trace (grounded) to the learner as the
// validator's verdict says — lifted under `binding` — and returns what it
// became. The trace is learned up to the step the verdict names
// (verdict.step, when inside the trace). For a violation, what the robot did
// after it is not part of the mistake, and kept in would let the negative
// machine learn the verb's own ending (avoid's arrival after touching the
// enemy). For a success, what follows it is the robot wandering on until
// its 30 actions end (an early model does not know it is done): kept in, the
// trace would not end with the verb's outcome like the teacher's do (intercept's
// catch), and the learner would drop the catch.
TraceUse learn_from_robot(VerbLearner& learner, const Pmts& robot_trace, const RoleBinding& binding,
                          const sim::Verdict& verdict, SymbolTable& symbols);

struct TeachingStepResult {
  Execution execution;                  // the robot's attempt (verdict: the validator's label)
  TraceUse use = TraceUse::kDropped;    // what its trace became
};

// One teaching step on the teacher's demonstration `teacher` (its scenario
// and trace): (2) perform with the current model, (3) label with the
// validator and learn from the robot's trace, (4) learn the teacher's
// demonstration. Errors (the scenario cannot bind the verb's roles, an
// invalid scenario) leave the learner unchanged.
Result<TeachingStepResult> teach_step(VerbLearner& learner, const Demonstration& teacher, SymbolTable& symbols,
                                      const TeachingOptions& options, const std::atomic<bool>* cancel = nullptr);

// One episode of a learning trajectory.
struct EpisodeRecord {
  std::int32_t episode = 0;          // 0-based; the model has learned `episode` teacher demonstrations
  std::string scenario;              // its source ("…/go.yaml#3", "generated:go:1#7")
  Label label = Label::kNeither;
  double planning_ms = 0;            // wall time of the execution (planning + simulation)
  // Recognition test before the step: none at episode 0 and for ml.
  std::optional<double> precision, recall, f1;
};

struct GeneralizationResult {
  std::int32_t scenarios = 0;
  std::int32_t success = 0, violation = 0, neither = 0;
  double rate() const { return scenarios ? static_cast<double>(success) / scenarios : 0.0; }
};

struct TrajectoryResult {
  std::string verb;
  TeachModel model = TeachModel::kSignature;
  std::uint64_t order_seed = 0;
  std::vector<EpisodeRecord> episodes;
  GeneralizationResult generalization;  // scenarios = 0 when options.generalization is 0
};

// The seed of trajectory n of an experiment seeded `seed`: every model of a
// verb sees the same scenario order in trajectory n (a paired comparison).
std::uint64_t trajectory_seed(std::uint64_t seed, std::int32_t n);

// Called after each episode (episodes done, total incl. generalization runs).
using TeachingProgress = std::function<void(std::int32_t, std::int32_t)>;

// Runs one learning trajectory of `verb` with a fresh model: its
// demonstrations in the order drawn from `order_seed`, one episode each,
// then the generalization check. The recognition negatives come from the
// other verbs of `demos`. Errors: no demonstration of the verb, fewer than
// 2, a cancelled run, or an execution error (naming the scenario).
Result<TrajectoryResult> run_trajectory(const DemonstrationSet& demos, const SymbolTable& symbols,
                                        const std::string& verb, TeachModel model, std::uint64_t order_seed,
                                        const TeachingOptions& options, const std::atomic<bool>* cancel = nullptr,
                                        const TeachingProgress& progress = {});

}  // namespace verbd
