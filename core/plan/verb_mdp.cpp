#include "core/plan/verb_mdp.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>

#include "core/qual/proposition.h"
#include "core/sim/action.h"

namespace verbd {

VerbMdp::VerbMdp(const sim::Scene& scene, const sim::RelationExtractor& extractor,
                 const RoleBinding& binding, const Vfsm& positive, const Vfsm* negative,
                 SymbolTable& symbols, double violation_cost, double stage_hint_weight,
                 bool forbid_unseen_contacts)
    : scene_(scene),
      extractor_(extractor),
      positive_(positive),
      negative_(negative),
      violation_cost_(violation_cost),
      stage_hint_weight_(stage_hint_weight),
      unreachable_h_(static_cast<double>(positive.depth() + 1)) {
  // The extractor interned every proposition it can produce: lift them all
  // now, so that planning threads only read the table.
  const std::size_t n = symbols.size();
  lifted_.resize(n);
  for (PropId p = 0; p < n; ++p) {
    lifted_[p] = symbols.intern(lift_proposition(symbols.name(p), binding));
  }
  // The contacts between two roles: candidates for forbidding.
  const std::size_t nodes = positive.node_count();
  hints_.resize(nodes);
  std::vector<PropId> contacts;
  if (forbid_unseen_contacts) {
    auto is_role = [&](const std::string& a) {
      return std::any_of(binding.begin(), binding.end(), [&](const auto& rb) { return rb.first == a; });
    };
    for (PropId p = 0; p < n; ++p) {
      const auto contact = as_contact(symbols.name(lifted_[p]));
      if (contact && is_role(contact->args[0]) && is_role(contact->args[1])) {
        contacts.push_back(lifted_[p]);
      }
    }
    std::sort(contacts.begin(), contacts.end());
    contacts.erase(std::unique(contacts.begin(), contacts.end()), contacts.end());
  }
  // Forbidden: the contacts no stage's demonstrations made and no edge asks
  // for. Not per stage: the stages the consistent learner keeps are too
  // coarse to say "not the place before the waypoint" (the contact orders
  // say it), and forbidding per stage would forbid follow's and intercept's
  // successful approaches.
  std::erase_if(contacts, [&](PropId c) {
    for (NodeId a = 0; a < nodes; ++a) {
      if (positive.stage_stats(a).of(c) > 0) return true;
      for (const Vfsm::Edge& e : positive.out_edges(a)) {
        if (e.label.contains(c)) return true;
      }
    }
    return false;
  });
  // The lifted DistanceDecreased propositions between two scene objects, with
  // the objects and their starting gap: the hints measured by their gap.
  std::vector<Hint> closing;
  for (std::size_t i = 0; i < scene_.objects.size(); ++i) {
    for (std::size_t j = 0; j < scene_.objects.size(); ++j) {
      const auto p = extractor_.prop(sim::Relation::kDistanceDecreased, i, j);
      if (!p || *p >= lifted_.size()) continue;
      const auto a = static_cast<std::int32_t>(i), b = static_cast<std::int32_t>(j);
      closing.push_back({lifted_[*p], a, b, gap(scene_.start, a, b)});
    }
  }
  for (NodeId a = 0; a < nodes; ++a) {
    const Vfsm::StageStats& st = positive.stage_stats(a);
    if (st.steps == 0) continue;
    for (const auto& [prop, share] : st.share) {
      if (share < kStageHintShare - 1e-9) continue;
      const PropId p = prop;  // a plain variable: clang 14 cannot capture a structured binding
      const auto c = std::find_if(closing.begin(), closing.end(), [&](const Hint& h) { return h.prop == p; });
      hints_[a].push_back(c != closing.end() ? *c : Hint{p});
    }
  }
  // A contact the episode starts with is its scene (a waypoint lying on the
  // place), not one the robot made: forbidding it would make every step a
  // violation.
  const verbd::State start =
      lift(extractor_.extract(sim::object_states(sim::initial_snapshot(scene_)), nullptr, nullptr));
  std::erase_if(contacts, [&](PropId c) { return start.contains(c); });
  if (positive.has_stage_stats()) forbidden_ = std::move(contacts);
  if (forbid_unseen_contacts) {
    for (const auto& [a, b] : positive.contact_orders()) {
      auto it = std::find(earlier_.begin(), earlier_.end(), a);
      if (it == earlier_.end()) {
        if (earlier_.size() == 64) continue;
        it = earlier_.insert(earlier_.end(), a);
      }
      orders_.emplace_back(static_cast<std::uint32_t>(it - earlier_.begin()), b);
    }
  }
}

verbd::State VerbMdp::lift(const verbd::State& grounded) const {
  std::vector<PropId> props;
  props.reserve(grounded.size());
  for (PropId p : grounded.props()) props.push_back(p < lifted_.size() ? lifted_[p] : p);
  return verbd::State(std::move(props));
}

VerbMdp::State VerbMdp::initial() const {
  State s{sim::initial_snapshot(scene_), {}, {}, {}, StreamingRecognizer(&positive_, negative_), 0};
  s.objects = sim::object_states(s.world);
  s.grounded = extractor_.extract(s.objects, nullptr, nullptr);
  s.lifted = lift(s.grounded);
  s.earlier_seen = earlier_seen(s.lifted, 0);
  std::vector<RecognitionEvent> events;
  s.recognizer.push_under_way(s.lifted, events);
  enter_stage(s, nullptr);
  s.potential = compute_potential(s);
  return s;
}

MdpStep<VerbMdp::State> VerbMdp::step(const State& s, int action) const {
  const sim::Action a = sim::all_actions()[static_cast<std::size_t>(action)];
  sim::Transition t = sim::advance(scene_, s.world, a);
  MdpStep<State> out{State{std::move(t.next), {}, {}, {}, s.recognizer, s.steps + 1}, 1.0, false};
  out.next.objects = sim::object_states(out.next.world);
  out.next.grounded = extractor_.extract(out.next.objects, &s.objects, &t.outcome.collided);
  out.next.lifted = lift(out.next.grounded);
  std::vector<RecognitionEvent> events;
  out.next.recognizer.push(out.next.lifted, events);
  out.next.earlier_seen = earlier_seen(out.next.lifted, s.earlier_seen);
  enter_stage(out.next, &s);
  out.next.potential = compute_potential(out.next);
  if (forbidden(out.next) || out.next.recognizer.violated_now()) {
    out.cost = violation_cost_;
    out.terminal = true;
  } else if (out.next.recognizer.accepted_now()) {
    out.cost = 0.0;
    out.terminal = true;
    out.goal = true;
  }
  return out;
}

std::uint64_t VerbMdp::key(const State& s) const {
  // FNV-1a over the discretized world (1 mm, 1 mrad, 1 mm/s) and the
  // machines' active nodes.
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](std::int64_t v) {
    h ^= static_cast<std::uint64_t>(v);
    h *= 1099511628211ull;
  };
  for (const auto& b : s.world.bodies) {
    for (float v : {b.x, b.y, b.angle, b.vx, b.vy, b.omega}) mix(std::llround(static_cast<double>(v) * 1000.0));
  }
  for (const auto& sc : s.world.scripts) mix((sc.intercepted ? 2 : 0) | (sc.arrived ? 1 : 0));
  mix(static_cast<std::int64_t>(s.earlier_seen));
  for (double g : s.entry_gaps) mix(std::llround(g * 1000.0));
  mix(-1);
  for (NodeId n : s.recognizer.positive_nodes()) mix(n);
  mix(-2);
  for (NodeId n : s.recognizer.negative_nodes()) mix(n);
  return h;
}

std::uint64_t VerbMdp::earlier_seen(const verbd::State& lifted, std::uint64_t before) const {
  for (std::size_t k = 0; k < earlier_.size(); ++k) {
    if (lifted.contains(earlier_[k])) before |= std::uint64_t{1} << k;
  }
  return before;
}

void VerbMdp::enter_stage(State& s, const State* before) const {
  s.stage = stage(s);
  if (before == nullptr) return;  // the start: the scene's gaps
  if (before->stage == s.stage) {
    s.entry_gaps = before->entry_gaps;
    return;
  }
  const auto& hints = hints_[s.stage];
  s.entry_gaps.clear();
  if (std::none_of(hints.begin(), hints.end(), [](const Hint& h) { return h.a >= 0; })) return;
  s.entry_gaps.assign(hints.size(), 0.0);
  for (std::size_t k = 0; k < hints.size(); ++k) {
    if (hints[k].a >= 0) s.entry_gaps[k] = gap(s.objects, hints[k].a, hints[k].b);
  }
}

double VerbMdp::gap(const std::vector<sim::ObjectState>& objects, std::int32_t a, std::int32_t b) const {
  const auto i = static_cast<std::size_t>(a), j = static_cast<std::size_t>(b);
  return std::hypot(objects[i].x - objects[j].x, objects[i].y - objects[j].y) - scene_.objects[i].radius -
         scene_.objects[j].radius;
}

double VerbMdp::compute_potential(const State& s) const {
  const std::int32_t h = s.recognizer.heuristic();
  if (h == Vfsm::kUnreachable) return unreachable_h_ + stage_hint_weight_;
  const auto& hints = hints_[s.stage];
  if (hints.empty() || stage_hint_weight_ == 0) return static_cast<double>(h);
  double missing = 0;
  for (std::size_t k = 0; k < hints.size(); ++k) {
    const Hint& hint = hints[k];
    const double entry_gap = hint.a < 0 ? 0.0 : s.entry_gaps.empty() ? hint.start_gap : s.entry_gaps[k];
    if (entry_gap < kMinHintGap) {
      missing += s.lifted.contains(hint.prop) ? 0 : 1;
      continue;
    }
    missing += distance_hint_share(gap(s.objects, hint.a, hint.b), entry_gap);
  }
  return static_cast<double>(h) + stage_hint_weight_ * missing / static_cast<double>(hints.size());
}

double distance_hint_share(double gap, double entry_gap) { return std::clamp(gap / entry_gap, 0.0, 1.0); }

bool VerbMdp::forbidden(const State& s) const {
  if (std::any_of(forbidden_.begin(), forbidden_.end(), [&](PropId c) { return s.lifted.contains(c); })) return true;
  return std::any_of(orders_.begin(), orders_.end(), [&](const auto& o) {
    return (s.earlier_seen >> o.first & 1) == 0 && s.lifted.contains(o.second);
  });
}

NodeId VerbMdp::stage(const State& s) const {
  NodeId at = Vfsm::kStart;
  for (NodeId n : s.recognizer.positive_nodes()) {
    if (!positive_.is_terminal(n) && positive_.distance_to_accept(n) < positive_.distance_to_accept(at)) at = n;
  }
  return at;
}

Result<Execution> execute(const sim::Scenario& scenario, const std::string& verb,
                          const RoleBinding& binding, const Vfsm& positive, const Vfsm* negative,
                          SymbolTable& symbols, const ExecuteOptions& options,
                          const std::atomic<bool>* cancel, const ExecutionProgress& progress) {
  const auto start_time = std::chrono::steady_clock::now();
  auto scene = sim::make_scene(scenario);
  if (!scene) return scene.error();
  for (const auto& [role, object] : binding) {
    if (!scenario.find(object)) {
      return Error{"the scenario has no object named '" + object + "'", "binding." + role};
    }
  }
  if (auto s = validate_binding(binding); !s) return s.error();
  sim::init_physics();
  const sim::RelationExtractor extractor(scene->objects, symbols);
  const VerbMdp mdp(*scene, extractor, binding, positive, negative, symbols, options.violation_cost,
                    options.stage_hint_weight, options.forbid_unseen_contacts);
  Uct<VerbMdp> uct(mdp, options.uct);

  Execution ex;
  ex.max_actions = options.max_actions;
  VerbMdp::State state = mdp.initial();
  ex.trajectory.objects = scene->objects;
  ex.trajectory.steps.push_back({sim::Action{}, state.objects, state.grounded, state.world});
  for (std::int32_t k = 0; k < options.max_actions; ++k) {
    if (cancel && cancel->load()) {
      ex.cancelled = true;
      break;
    }
    const Decision d = uct.decide(state, options.max_actions - k, cancel);
    ex.simulations += d.simulations;
    ex.transitions += d.transitions;
    if (cancel && cancel->load()) {
      ex.cancelled = true;
      break;
    }
    MdpStep<VerbMdp::State> t = mdp.step(state, d.action);
    state = std::move(t.next);
    ex.trajectory.steps.push_back({sim::all_actions()[static_cast<std::size_t>(d.action)],
                                   state.objects, state.grounded, state.world});
    if (options.on_step) options.on_step(ex.trajectory.steps.back());
    uct.advance(state);
    if (progress) progress(k + 1, options.max_actions);
    if (t.terminal) {
      ex.accepted = state.recognizer.accepted_now();
      ex.violated = state.recognizer.violated_now() || mdp.forbidden(state);
      break;
    }
  }
  if (auto s = finish_execution(ex, verb, binding, symbols, start_time); !s) return s.error();
  return ex;
}

Status finish_execution(Execution& ex, const std::string& verb, const RoleBinding& binding,
                        const SymbolTable& symbols, std::chrono::steady_clock::time_point start) {
  if (sim::find_verb(verb) != nullptr) {
    auto verdict = sim::validate(verb, ex.trajectory.states(), symbols, binding);
    if (!verdict) return verdict.error();
    ex.verdict = *verdict;
  }
  ex.planning_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return Status::Ok();
}

}  // namespace verbd
