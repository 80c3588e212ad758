#include "core/teach/teaching.h"

#include "core/qual/random.h"
#include "core/recognize/recognizer.h"
#include "core/sim/generator.h"
#include "core/sim/validators.h"

namespace verbd {

TraceUse trace_use(Label label) {
  switch (label) {
    case Label::kSuccess: return TraceUse::kPositive;
    case Label::kViolation: return TraceUse::kNegative;
    case Label::kNeither: return TraceUse::kDropped;
  }
  return TraceUse::kDropped;
}

VerbLearner::VerbLearner(std::string verb, TeachModel model, double fraction)
    : verb_(std::move(verb)), model_(model), fraction_(fraction) {}

void VerbLearner::add_positive(Pmts lifted, bool from_teacher, const SymbolTable& symbols) {
  positives_.push_back(std::move(lifted));
  teacher_ += from_teacher ? 1 : 0;
  relearn(symbols);
}

void VerbLearner::add_negative(Pmts lifted, const SymbolTable& symbols) {
  negatives_.push_back(std::move(lifted));
  relearn(symbols);
}

void VerbLearner::relearn(const SymbolTable& symbols) {
  if (model_ == TeachModel::kMl) {
    ml_ = MlModel::fit(positives_);
    return;
  }
  const VfsmKind kind = *vfsm_kind_of(model_);
  positive_ = positives_.empty() ? Vfsm() : learn_vfsm(kind, positives_, symbols, fraction_);
  negative_ = negatives_.empty() ? Vfsm() : learn_vfsm(kind, negatives_, symbols, fraction_, true);
}

Result<Execution> VerbLearner::perform(const sim::Scenario& scenario, const RoleBinding& binding,
                                       SymbolTable& symbols, const TeachingOptions& options,
                                       const std::atomic<bool>* cancel) const {
  PlannerOptions planner;
  planner.planner = planner_of(model_);
  planner.uct = options.execute;
  planner.ml = options.ml;
  planner.max_actions = options.max_actions;
  const VerbModels models{&positive_, negative_.empty() ? nullptr : &negative_, &ml_};
  return execute_verb(scenario, verb_, binding, models, symbols, planner, cancel);
}

namespace {

// An execution error, placed in its scenario.
Error in_scenario(const Error& e, const std::string& source) {
  return Error{e.message, e.where.empty() ? source : source + ": " + e.where};
}

}  // namespace

TraceUse learn_from_robot(VerbLearner& learner, const Pmts& robot_trace, const RoleBinding& binding,
                          const sim::Verdict& verdict, SymbolTable& symbols) {
  const TraceUse use = trace_use(verdict.label);
  if (use == TraceUse::kDropped) return use;
  Pmts lifted = lift_trace(robot_trace, binding, symbols);
  if (verdict.step >= 0 && static_cast<std::size_t>(verdict.step) + 1 < lifted.size()) {
    lifted.resize(static_cast<std::size_t>(verdict.step) + 1);
  }
  if (use == TraceUse::kPositive) {
    learner.add_positive(std::move(lifted), false, symbols);
  } else {
    learner.add_negative(std::move(lifted), symbols);
  }
  return use;
}

Result<TeachingStepResult> teach_step(VerbLearner& learner, const Demonstration& teacher, SymbolTable& symbols,
                                      const TeachingOptions& options, const std::atomic<bool>* cancel) {
  const auto binding = sim::bind_roles(teacher.scenario, learner.verb());
  if (!binding) {
    return Error{"the scenario cannot bind the roles of '" + learner.verb() + "'", teacher.scenario.source};
  }
  auto ex = learner.perform(teacher.scenario, *binding, symbols, options, cancel);
  if (!ex) return in_scenario(ex.error(), teacher.scenario.source);
  if (ex->cancelled) return Error{"cancelled", teacher.scenario.source};
  TeachingStepResult r;
  r.use = learn_from_robot(learner, ex->trajectory.states(), *binding, ex->verdict, symbols);
  learner.add_positive(lift_trace(teacher.trace, *binding, symbols), true, symbols);
  r.execution = std::move(ex).value();
  return r;
}

std::uint64_t trajectory_seed(std::uint64_t seed, std::int32_t n) {
  return seed * 1000003u + static_cast<std::uint64_t>(n);
}

namespace {

// A planner seed per episode, from the trajectory's seed.
std::uint64_t episode_seed(std::uint64_t order_seed, std::uint64_t episode) {
  return splitmix64_mix(order_seed + SplitMix64::kGamma * (episode + 1));
}

}  // namespace

Result<TrajectoryResult> run_trajectory(const DemonstrationSet& demos, const SymbolTable& base,
                                        const std::string& verb, TeachModel model, std::uint64_t order_seed,
                                        const TeachingOptions& options, const std::atomic<bool>* cancel,
                                        const TeachingProgress& progress) {
  auto it = demos.by_verb.find(verb);
  if (it == demos.by_verb.end()) return Error{"no demonstrations of '" + verb + "'", "verb"};
  const auto& own = it->second;
  if (own.size() < 2) return Error{"needs at least 2 demonstrations of '" + verb + "'", "verb"};
  if (options.generalization < 0) return Error{"must be 0 or more", "generalization"};
  SymbolTable symbols = base;  // lifting and execution intern new propositions

  // The recognition test's cases: V's own demonstrations (each held out in
  // its episode) and the other verbs' (the negatives' pool).
  const bool recognizes = model != TeachModel::kMl;
  std::vector<RecognitionCase> own_cases, other_cases;
  if (recognizes) {
    for (const auto& d : own) own_cases.push_back(prepare_recognition_case(d, verb, symbols));
    for (const auto& [other, list] : demos.by_verb) {
      if (other == verb) continue;
      for (const auto& d : list) other_cases.push_back(prepare_recognition_case(d, verb, symbols));
    }
  }

  Rng rng(order_seed);
  std::vector<std::size_t> order(own.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  rng.shuffle(order);

  const auto total = static_cast<std::int32_t>(own.size()) + options.generalization;
  TrajectoryResult out;
  out.verb = verb;
  out.model = model;
  out.order_seed = order_seed;
  VerbLearner learner(verb, model, options.fraction);
  TeachingOptions step_options = options;
  for (std::size_t e = 0; e < order.size(); ++e) {
    const Demonstration& demo = own[order[e]];
    EpisodeRecord rec;
    rec.episode = static_cast<std::int32_t>(e);
    rec.scenario = demo.scenario.source;
    // (1) The recognition test, from the second episode on.
    if (recognizes && e > 0) {
      std::vector<std::size_t> pick(other_cases.size());
      for (std::size_t i = 0; i < pick.size(); ++i) pick[i] = i;
      rng.shuffle(pick);
      std::vector<const RecognitionCase*> test{&own_cases[order[e]]};
      for (std::size_t i = 0; i < pick.size() && i < static_cast<std::size_t>(options.negatives); ++i) {
        test.push_back(&other_cases[pick[i]]);
      }
      const RecognitionScore s = score_recognition(learner.positive_machine(), learner.positives(), test, verb,
                                                   options.forbid_relations, symbols);
      rec.precision = s.precision;
      rec.recall = s.recall;
      rec.f1 = s.f1;
    }
    // (2)–(4) The teaching step.
    step_options.execute.uct.seed = episode_seed(order_seed, e);
    auto step = teach_step(learner, demo, symbols, step_options, cancel);
    if (!step) return step.error();
    rec.label = step->execution.verdict.label;
    rec.planning_ms = step->execution.planning_seconds * 1000.0;
    out.episodes.push_back(std::move(rec));
    if (progress) progress(static_cast<std::int32_t>(e + 1), total);
  }

  // §2b: the final model on generated scenarios it never saw.
  for (std::int32_t i = 0; i < options.generalization; ++i) {
    const std::uint64_t index = options.generalization_offset + static_cast<std::uint64_t>(i);
    auto sc = sim::generate_scenario(verb, options.generalization_seed, index, options.generalization_family);
    if (!sc) return sc.error();
    const auto binding = sim::bind_roles(*sc, verb);
    if (!binding) return Error{"the generated scenario cannot bind the roles of '" + verb + "'", sc->source};
    step_options.execute.uct.seed = episode_seed(order_seed, own.size() + index);
    auto ex = learner.perform(*sc, *binding, symbols, step_options, cancel);
    if (!ex) return in_scenario(ex.error(), sc->source);
    if (ex->cancelled) return Error{"cancelled", sc->source};
    ++out.generalization.scenarios;
    switch (ex->verdict.label) {
      case Label::kSuccess: ++out.generalization.success; break;
      case Label::kViolation: ++out.generalization.violation; break;
      case Label::kNeither: ++out.generalization.neither; break;
    }
    if (progress) progress(static_cast<std::int32_t>(own.size()) + i + 1, total);
  }
  return out;
}

}  // namespace verbd
