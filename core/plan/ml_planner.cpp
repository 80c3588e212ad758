#include "core/plan/ml_planner.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <limits>
#include <thread>

#include "core/sim/action.h"

namespace verbd {

namespace {

constexpr double kNoLeaf = -std::numeric_limits<double>::infinity();

// What the planner needs of the world, shared read-only by the look-ahead
// threads: the scene, its extractor, and grounded → lifted proposition ids
// for every proposition the extractor can produce (interned up front, so
// that the threads never write the symbol table).
struct Context {
  const sim::Scene& scene;
  const sim::RelationExtractor& extractor;
  const MlModel& model;
  std::vector<PropId> lifted;
  const std::atomic<bool>* cancel;

  bool cancelled() const { return cancel && cancel->load(std::memory_order_relaxed); }

  // The lifted relational state: sorted and deduplicated, so each lifted
  // proposition counts once per step however many grounded ones map to it.
  State lift(const State& grounded) const {
    std::vector<PropId> props;
    props.reserve(grounded.size());
    for (PropId p : grounded.props()) props.push_back(p < lifted.size() ? lifted[p] : p);
    return State(std::move(props));
  }
};

// One simulated step: the world after `action`, its object states and the
// grounded relational state.
struct Step {
  sim::WorldSnapshot world;
  std::vector<sim::ObjectState> objects;
  State grounded;
};

Step simulate(const Context& c, const sim::WorldSnapshot& from, const std::vector<sim::ObjectState>& objects,
              int action) {
  sim::Transition t = sim::advance(c.scene, from, sim::all_actions()[static_cast<std::size_t>(action)]);
  Step s{std::move(t.next), {}, {}};
  s.objects = sim::object_states(s.world);
  s.grounded = c.extractor.extract(s.objects, &objects, &t.outcome.collided);
  return s;
}

void add_counts(std::vector<std::int32_t>& counts, const State& lifted, std::int32_t delta) {
  for (PropId p : lifted.props()) {
    if (p >= counts.size()) counts.resize(p + 1, 0);
    counts[p] += delta;
  }
}

// Depth-first exhaustive look-ahead below one node. `counts` are the true-step
// counts of the trace from step 0 to this node (`steps` states); they are
// updated in place on the way down and restored on the way up, so a leaf
// costs one simulated step and one likelihood over the model's features.
class LookAhead {
 public:
  LookAhead(const Context& c, std::vector<std::int32_t> counts) : c_(c), counts_(std::move(counts)) {}

  // The best log-likelihood over the leaves `remaining` actions below the
  // node after `action` from (`world`, `objects`); kNoLeaf when cancelled.
  double subtree(const sim::WorldSnapshot& world, const std::vector<sim::ObjectState>& objects,
                 std::int32_t steps, int action, std::int32_t remaining) {
    if (c_.cancelled()) return kNoLeaf;
    const Step s = simulate(c_, world, objects, action);
    ++transitions_;
    const State lifted = c_.lift(s.grounded);
    add_counts(counts_, lifted, +1);
    double best = kNoLeaf;
    if (remaining == 0) {
      ++leaves_;
      best = c_.model.log_likelihood(counts_, steps + 1);
    } else {
      for (int a = 0; a < 9; ++a) {
        best = std::max(best, subtree(s.world, s.objects, steps + 1, a, remaining - 1));
      }
    }
    add_counts(counts_, lifted, -1);
    return best;
  }

  std::int64_t leaves() const { return leaves_; }
  std::int64_t transitions() const { return transitions_; }

 private:
  const Context& c_;
  std::vector<std::int32_t> counts_;
  std::int64_t leaves_ = 0, transitions_ = 0;
};

struct Choice {
  int action = -1;           // -1 when cancelled
  double likelihood = kNoLeaf;
  std::int64_t leaves = 0, transitions = 0;
};

// The first action of the best path of `depth` actions from the current
// node. Each of the 9 root subtrees is searched whole by one thread and the
// results are compared in action order (strictly better wins), so the choice
// is the same for any thread count.
Choice decide(const Context& c, const sim::WorldSnapshot& world, const std::vector<sim::ObjectState>& objects,
              const std::vector<std::int32_t>& counts, std::int32_t steps, std::int32_t depth,
              std::int32_t threads) {
  std::array<double, 9> best{};
  std::array<std::int64_t, 9> leaves{}, transitions{};
  auto search = [&](int a) {
    LookAhead la(c, counts);
    best[static_cast<std::size_t>(a)] = la.subtree(world, objects, steps, a, depth - 1);
    leaves[static_cast<std::size_t>(a)] = la.leaves();
    transitions[static_cast<std::size_t>(a)] = la.transitions();
  };
  const int workers = std::clamp(threads, 1, 9);
  if (workers == 1) {
    for (int a = 0; a < 9; ++a) search(a);
  } else {
    std::atomic<int> next{0};
    std::vector<std::thread> pool;
    for (int w = 0; w < workers; ++w) {
      pool.emplace_back([&] {
        for (int a = next++; a < 9; a = next++) search(a);
      });
    }
    for (auto& t : pool) t.join();
  }
  Choice ch;
  for (int a = 0; a < 9; ++a) {
    ch.leaves += leaves[static_cast<std::size_t>(a)];
    ch.transitions += transitions[static_cast<std::size_t>(a)];
    if (best[static_cast<std::size_t>(a)] > ch.likelihood) {
      ch.likelihood = best[static_cast<std::size_t>(a)];
      ch.action = a;
    }
  }
  if (c.cancelled()) ch.action = -1;
  return ch;
}

// The binding must be valid and name the scenario's objects; for a verb WW2D
// knows, it must bind exactly the verb's roles.
Status check_binding(const sim::Scenario& scenario, const sim::VerbInfo* verb, const RoleBinding& binding) {
  if (auto s = validate_binding(binding); !s) return s.error();
  if (verb) {
    if (auto s = check_roles_of(verb->name, verb->roles, binding); !s) return s.error();
  }
  for (const auto& [role, object] : binding) {
    if (!scenario.find(object)) {
      return Error{"the scenario has no object named '" + object + "'", "binding." + role};
    }
  }
  if (!verb) return Status::Ok();
  for (const auto& role : verb->roles) {
    const bool bound = std::any_of(binding.begin(), binding.end(), [&](const auto& b) { return b.first == role; });
    if (!bound) return Error{"the role '" + role + "' is not bound", "binding." + role};
  }
  return Status::Ok();
}

}  // namespace

Result<Execution> execute_ml(const sim::Scenario& scenario, const std::string& verb,
                             const RoleBinding& binding, const MlModel& model, SymbolTable& symbols,
                             const MlPlanOptions& options, const std::atomic<bool>* cancel,
                             const ExecutionProgress& progress) {
  const auto start_time = std::chrono::steady_clock::now();
  if (options.depth < 1) return Error{"must be at least 1", "depth"};
  if (options.max_actions < 0) return Error{"must not be negative", "max_actions"};
  if (options.threads < 1) return Error{"must be at least 1", "threads"};
  const sim::VerbInfo* info = sim::find_verb(verb);  // null for a verb without a validator
  auto scene = sim::make_scene(scenario);
  if (!scene) return scene.error();
  if (auto s = check_binding(scenario, info, binding); !s) return s.error();
  sim::init_physics();
  const sim::RelationExtractor extractor(scene->objects, symbols);
  Context c{*scene, extractor, model, {}, cancel};
  c.lifted.resize(symbols.size());
  for (PropId p = 0; p < c.lifted.size(); ++p) c.lifted[p] = symbols.intern(lift_proposition(symbols.name(p), binding));

  // The executed trace so far: its last world and the true-step counts of
  // its lifted states from step 0.
  Execution ex;
  ex.max_actions = options.max_actions;
  ex.trajectory.objects = scene->objects;
  sim::WorldSnapshot world = sim::initial_snapshot(*scene);
  std::vector<sim::ObjectState> objects = sim::object_states(world);
  State grounded = extractor.extract(objects, nullptr, nullptr);
  std::vector<std::int32_t> counts(symbols.size(), 0);
  add_counts(counts, c.lift(grounded), +1);
  ex.trajectory.steps.push_back({sim::Action{}, objects, grounded, world});
  for (std::int32_t k = 0; k < options.max_actions; ++k) {
    if (c.cancelled()) {
      ex.cancelled = true;
      break;
    }
    const auto steps = static_cast<std::int32_t>(ex.trajectory.steps.size());
    // Near the horizon the look-ahead only goes as far as actions remain.
    const std::int32_t depth = std::min(options.depth, options.max_actions - k);
    const Choice ch = decide(c, world, objects, counts, steps, depth, options.threads);
    ex.simulations += ch.leaves;
    ex.transitions += ch.transitions;
    if (ch.action < 0) {
      ex.cancelled = true;
      break;
    }
    if (!(ch.likelihood > model.log_likelihood(counts, steps))) break;  // no extension improves
    Step s = simulate(c, world, objects, ch.action);
    add_counts(counts, c.lift(s.grounded), +1);
    ex.trajectory.steps.push_back({sim::all_actions()[static_cast<std::size_t>(ch.action)], s.objects,
                                   s.grounded, s.world});
    world = std::move(s.world);
    objects = std::move(s.objects);
    if (options.on_step) options.on_step(ex.trajectory.steps.back());
    if (progress) progress(k + 1, options.max_actions);
  }
  if (auto s = finish_execution(ex, verb, binding, symbols, start_time); !s) return s.error();
  return ex;
}

}  // namespace verbd
