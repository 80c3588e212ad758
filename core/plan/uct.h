// UCT (Kocsis & Szepesvári) for deterministic, cost-minimising MDPs, as the
// executor of verbs plans with it (DESIGN.md §3).
//
// A Model supplies:
//   using State = …;                          copyable
//   int actions() const;                      number of actions (9 in WW2D)
//   MdpStep<State> step(const State&, int a) const;  deterministic
//   std::uint64_t key(const State&) const;    the discretized state: equal keys
//                                             share a tree node
//   double potential(const State&) const;     h(s) for shaping (0 = none)
// Costs are discounted by gamma; with shaping on, each step's cost gets
// gamma·h(s′) − h(s) added, which telescopes along any path (potential-based
// shaping keeps the optimal policy).
//
// Selection minimises cost: argmin Q − c·sqrt(ln N / n) (the bonus is
// subtracted: exploring must look cheaper, not dearer), untried actions
// first, ties broken at random from the seed. One node is added per
// simulation; below the tree a rollout takes random actions for up to
// rollout_depth steps (default none; UctOptions::rollout_repeat makes them
// sticky), and a non-terminal leaf is scored pessimistically, plus its
// potential when shaping (see UctOptions::leaf_step_cost).
//
// The model is deterministic, so a simulation that reaches a goal
// (MdpStep::goal) is a plan that will reach it when executed. Each tree keeps
// the cheapest such plan (its tree and rollout actions); decide() then
// returns the plan's next action, whatever the means say — a mean mixes the
// rollouts' blunders into a good action's cost, so a fast but narrow way to
// the goal (past a moving enemy) looks worse than waiting. Searching goes
// on at each decision and replaces the plan by a cheaper one.
//
// The tree is keyed on Model::key, not on strings; after an executed action,
// advance() keeps the subtree of the observed state (or starts afresh when
// the state left the tree). Root parallelism: `threads` independent trees
// with seeds seed+k whose root statistics are summed — deterministic for a
// given seed and thread count. A Uct object is not thread-safe; the Model's
// const methods must be (each thread calls them on its own states).
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <thread>
#include <unordered_map>
#include <vector>

#include "core/qual/random.h"

namespace verbd {

template <typename State>
struct MdpStep {
  State next;
  double cost = 1.0;
  bool terminal = false;
  // A terminal step that reaches the goal (not a violation): a simulation
  // ending so is a plan (see Uct). False: the model offers no plans.
  bool goal = false;
};

struct UctOptions {
  std::int32_t iterations = 200;    // simulations per decision (per thread)
  double exploration = 1.0;         // c
  std::int32_t max_depth = 30;      // horizon of a simulation (tree + rollout)
  // Random steps below the tree before the leaf is scored. 0: the leaf is
  // scored by its potential alone — with shaping, the low-variance choice.
  std::int32_t rollout_depth = 0;
  // The chance that a rollout step repeats the rollout's previous action
  // (its first step draws uniformly). 0: every step uniform. Held actions
  // carry an agent across the room where uniform ones dither in place.
  double rollout_repeat = 0;
  double gamma = 0.9;               // discount, also the shaping's gamma
  // A simulation that ends at a non-terminal leaf with L steps of its
  // horizon left counts the pessimistic rest: leaf_step_cost per step,
  // discounted, (1 − gamma^L)/(1 − gamma) — as if acceptance never came —
  // as the leaf's shaped cost-to-go. With shaping, the path's shaped costs
  // have added gamma^T·h(leaf) − h(root), so the leaf's unshaped estimate
  // is rest + h(leaf): stopping early never looks cheaper than going on,
  // and leaves closer to acceptance look cheaper. (Subtracting h(leaf) here
  // as well, as an earlier version did, cancels that term exactly and
  // leaves the heuristic no say.) 0: leaves count nothing.
  double leaf_step_cost = 1.0;
  bool shaping = true;
  std::uint64_t seed = 1;
  std::int32_t threads = 1;
};

struct ActionStat {
  std::int32_t action = 0;
  std::int64_t visits = 0;
  double q = 0;  // mean discounted (shaped) cost-to-go
};

struct Decision {
  std::int32_t action = 0;
  std::vector<ActionStat> stats;  // per action at the root, summed over threads
  std::int64_t simulations = 0;
  std::int64_t transitions = 0;   // Model::step calls
  // The action is the next of a plan found to reach the goal, and the plan
  // has this many steps left (0: no plan; the action has the lowest mean).
  std::int32_t plan_steps = 0;
};

// The shaped cost of one step: cost + gamma·h(next) − h(s). Summed with
// discount gamma along a path s0…sT it adds gamma^T·h(sT) − h(s0) to the
// path's cost: the policy-invariant potential-based form.
inline double shaped_cost(double cost, double gamma, double h_s, double h_next) {
  return cost + gamma * h_next - h_s;
}

// The UCB choice among a node's actions: untried first (the lowest index
// among those drawn first by `rng`), else argmin q − c·sqrt(ln N / n) with
// random tie-breaking. Exposed for testing.
inline std::int32_t ucb_select(const std::vector<ActionStat>& stats, std::int64_t total, double c,
                               Rng& rng) {
  std::vector<std::int32_t> best;
  double best_v = std::numeric_limits<double>::infinity();
  bool untried = false;
  for (const ActionStat& s : stats) {
    if (s.visits == 0) {
      if (!untried) best.clear();
      untried = true;
      best.push_back(s.action);
      continue;
    }
    if (untried) continue;
    const double v = s.q - c * std::sqrt(std::log(static_cast<double>(std::max<std::int64_t>(total, 1))) /
                                         static_cast<double>(s.visits));
    if (v < best_v - 1e-12) {
      best_v = v;
      best.assign(1, s.action);
    } else if (std::abs(v - best_v) <= 1e-12) {
      best.push_back(s.action);
    }
  }
  return best[rng.below(best.size())];
}

template <typename Model>
class Uct {
 public:
  using State = typename Model::State;

  Uct(const Model& model, UctOptions options) : model_(model), options_(options) {
    const auto t = static_cast<std::size_t>(std::max(1, options_.threads));
    for (std::size_t k = 0; k < t; ++k) trees_.push_back(std::make_unique<Tree>(options_.seed + k));
  }

  // Plans from `state` with `horizon` steps left and returns the next action
  // of the cheapest plan to the goal found (over all trees; ties: the first
  // tree), else the action with the lowest mean cost at the root (ties: most
  // visits, then lowest index). `cancel`, when set, stops the search early.
  Decision decide(const State& state, std::int32_t horizon,
                  const std::atomic<bool>* cancel = nullptr) {
    const std::uint64_t root = model_.key(state);
    for (auto& tree : trees_) {
      if (tree->plan.root != root) tree->plan = Plan{};
    }
    const auto run = [&](Tree& tree) {
      for (std::int32_t it = 0; it < options_.iterations; ++it) {
        if (cancel && cancel->load(std::memory_order_relaxed)) break;
        simulate(tree, state, root, std::min(horizon, options_.max_depth));
        ++tree.simulations;
      }
    };
    if (trees_.size() == 1) {
      run(*trees_[0]);
    } else {
      std::vector<std::thread> pool;
      for (std::size_t k = 1; k < trees_.size(); ++k) pool.emplace_back(run, std::ref(*trees_[k]));
      run(*trees_[0]);
      for (auto& th : pool) th.join();
    }
    Decision d;
    const int n = model_.actions();
    d.stats.resize(static_cast<std::size_t>(n));
    for (int a = 0; a < n; ++a) d.stats[static_cast<std::size_t>(a)].action = a;
    const Plan* plan = nullptr;
    for (auto& tree : trees_) {
      if (!tree->plan.actions.empty() && (!plan || tree->plan.cost < plan->cost - 1e-12)) plan = &tree->plan;
      d.simulations += tree->simulations;
      d.transitions += tree->transitions;
      tree->simulations = tree->transitions = 0;
      auto it = tree->nodes.find(root);
      if (it == tree->nodes.end()) continue;
      for (int a = 0; a < n; ++a) {
        const ActionStat& s = it->second.stats[static_cast<std::size_t>(a)];
        ActionStat& sum = d.stats[static_cast<std::size_t>(a)];
        if (s.visits == 0) continue;
        sum.q = (sum.q * static_cast<double>(sum.visits) + s.q * static_cast<double>(s.visits)) /
                static_cast<double>(sum.visits + s.visits);
        sum.visits += s.visits;
      }
    }
    std::int32_t best = 0;
    for (int a = 1; a < n; ++a) {
      const ActionStat& x = d.stats[static_cast<std::size_t>(a)];
      const ActionStat& b = d.stats[static_cast<std::size_t>(best)];
      if (x.visits == 0) continue;
      if (b.visits == 0 || x.q < b.q - 1e-12 || (std::abs(x.q - b.q) <= 1e-12 && x.visits > b.visits)) {
        best = a;
      }
    }
    d.action = best;
    if (plan) {
      d.action = plan->actions.front();
      d.plan_steps = static_cast<std::int32_t>(plan->actions.size());
    }
    return d;
  }

  // After executing an action and observing `state`: keep what the trees
  // know below it; nodes unreachable from it are dropped.
  void advance(const State& observed) {
    const std::uint64_t root = model_.key(observed);
    for (auto& tree : trees_) {
      // The plan goes on when its first step is the one observed.
      Plan& plan = tree->plan;
      if (!plan.actions.empty() && plan.keys.front() == root) {
        plan.cost = (plan.cost - plan.costs.front()) / options_.gamma;
        plan.actions.erase(plan.actions.begin());
        plan.keys.erase(plan.keys.begin());
        plan.costs.erase(plan.costs.begin());
        plan.root = root;
      }
      if (plan.actions.empty() || plan.root != root) plan = Plan{};
      if (!tree->nodes.count(root)) {
        tree->nodes.clear();  // the observed state left the tree: replan afresh
        continue;
      }
      std::unordered_map<std::uint64_t, Node> kept;
      std::vector<std::uint64_t> todo{root};
      while (!todo.empty()) {
        const std::uint64_t k = todo.back();
        todo.pop_back();
        auto it = tree->nodes.find(k);
        if (it == tree->nodes.end() || kept.count(k)) continue;  // visited once: cycle-safe
        for (std::uint64_t child : it->second.children) {
          if (child != kNoChild) todo.push_back(child);
        }
        kept.emplace(k, std::move(it->second));
      }
      tree->nodes = std::move(kept);
    }
  }

  std::size_t tree_size() const {
    std::size_t n = 0;
    for (const auto& t : trees_) n += t->nodes.size();
    return n;
  }

 private:
  static constexpr std::uint64_t kNoChild = std::numeric_limits<std::uint64_t>::max();

  struct Node {
    std::vector<ActionStat> stats;
    std::vector<std::uint64_t> children;  // key of the state each action led to
    // The model is deterministic: each action's outcome is simulated once
    // and kept (with its shaped cost), so a simulation costs one new
    // transition however deep the tree.
    std::vector<std::optional<std::pair<MdpStep<State>, double>>> outcomes;
    std::int64_t visits = 0;
  };
  // A simulation that reached the goal from `root`: per step its action,
  // the key of the state it led to and its shaped cost; `cost` is their
  // discounted sum.
  struct Plan {
    std::uint64_t root = 0;
    std::vector<std::int32_t> actions;
    std::vector<std::uint64_t> keys;
    std::vector<double> costs;
    double cost = std::numeric_limits<double>::infinity();
  };
  struct Tree {
    explicit Tree(std::uint64_t seed) : rng(seed) {}
    std::unordered_map<std::uint64_t, Node> nodes;
    Plan plan;
    Rng rng;
    std::int64_t simulations = 0;
    std::int64_t transitions = 0;
  };

  Node make_node() const {
    Node n;
    const int a = model_.actions();
    n.stats.resize(static_cast<std::size_t>(a));
    for (int k = 0; k < a; ++k) n.stats[static_cast<std::size_t>(k)].action = k;
    n.children.assign(static_cast<std::size_t>(a), kNoChild);
    n.outcomes.resize(static_cast<std::size_t>(a));
    return n;
  }

  double shaped(const State& s, const MdpStep<State>& t) const {
    if (!options_.shaping) return t.cost;
    const double hn = t.terminal ? 0.0 : model_.potential(t.next);
    return shaped_cost(t.cost, options_.gamma, model_.potential(s), hn);
  }

  // One simulation from the root; returns nothing, backs costs up the path.
  void simulate(Tree& tree, const State& root, std::uint64_t root_key, std::int32_t depth) {
    struct Visit {
      std::uint64_t key;
      std::int32_t action;
      double cost;
    };
    std::vector<Visit> path;
    State s = root;
    std::uint64_t key = model_.key(s);
    if (!tree.nodes.count(key)) tree.nodes.emplace(key, make_node());
    bool terminal = false;
    bool goal = false;
    bool expanded = false;
    std::int32_t d = 0;
    // The rollout's steps, in case they reach the goal.
    std::vector<std::int32_t> roll_actions;
    std::vector<std::uint64_t> roll_keys;
    std::vector<double> roll_costs;
    // Selection and expansion.
    while (d < depth && !terminal && !expanded) {
      Node& node = tree.nodes.at(key);
      const std::int32_t a = ucb_select(node.stats, node.visits, options_.exploration, tree.rng);
      auto& cached = node.outcomes[static_cast<std::size_t>(a)];
      if (!cached) {
        MdpStep<State> t = model_.step(s, a);
        ++tree.transitions;
        const double c = shaped(s, t);
        cached.emplace(std::move(t), c);
        node.children[static_cast<std::size_t>(a)] = model_.key(cached->first.next);
      }
      const std::uint64_t next_key = node.children[static_cast<std::size_t>(a)];
      path.push_back({key, a, cached->second});
      terminal = cached->first.terminal;
      goal = cached->first.goal;
      s = cached->first.next;
      key = next_key;
      ++d;
      if (!tree.nodes.count(key)) {
        if (!terminal) tree.nodes.emplace(key, make_node());
        expanded = true;
      } else if (std::any_of(path.begin(), path.end(), [&](const Visit& v) { return v.key == key; })) {
        // Back at a state of this simulation's own path (e.g. "stay"): leave
        // the tree here, so one simulation backs each node up at most once.
        expanded = true;
      }
    }
    // Rollout: random actions below the tree.
    double tail = 0, discount = 1;
    std::int32_t a = -1;
    for (std::int32_t r = 0; r < options_.rollout_depth && d < depth && !terminal; ++r, ++d) {
      if (a < 0 || tree.rng.uniform() >= options_.rollout_repeat) {
        a = static_cast<std::int32_t>(tree.rng.below(static_cast<std::uint64_t>(model_.actions())));
      }
      MdpStep<State> t = model_.step(s, a);
      ++tree.transitions;
      const double c = shaped(s, t);
      tail += discount * c;
      discount *= options_.gamma;
      terminal = t.terminal;
      goal = t.goal;
      roll_actions.push_back(a);
      roll_keys.push_back(model_.key(t.next));
      roll_costs.push_back(c);
      s = std::move(t.next);
    }
    double g = tail;
    if (!terminal && options_.leaf_step_cost != 0) {
      const double left = static_cast<double>(depth - d);
      const double rest = options_.gamma < 1.0
                              ? (1.0 - std::pow(options_.gamma, left)) / (1.0 - options_.gamma)
                              : left;
      g += discount * options_.leaf_step_cost * rest;
    }
    for (std::size_t k = path.size(); k-- > 0;) {
      g = path[k].cost + options_.gamma * g;
      Node& node = tree.nodes.at(path[k].key);
      ActionStat& st = node.stats[static_cast<std::size_t>(path[k].action)];
      ++node.visits;
      ++st.visits;
      st.q += (g - st.q) / static_cast<double>(st.visits);
    }
    if (terminal && goal && !path.empty() && g < tree.plan.cost - 1e-12) {
      Plan& p = tree.plan;
      p = Plan{};
      p.root = root_key;
      p.cost = g;
      for (std::size_t k = 0; k < path.size(); ++k) {
        p.actions.push_back(path[k].action);
        p.keys.push_back(k + 1 < path.size() ? path[k + 1].key : key);
        p.costs.push_back(path[k].cost);
      }
      p.actions.insert(p.actions.end(), roll_actions.begin(), roll_actions.end());
      p.keys.insert(p.keys.end(), roll_keys.begin(), roll_keys.end());
      p.costs.insert(p.costs.end(), roll_costs.begin(), roll_costs.end());
    }
  }

  const Model& model_;
  UctOptions options_;
  std::vector<std::unique_ptr<Tree>> trees_;
};

}  // namespace verbd
