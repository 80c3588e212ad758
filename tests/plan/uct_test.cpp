// UCT on hand-made statistics and toy deterministic MDPs whose optimum is
// known.
#include "core/plan/uct.h"

#include <gtest/gtest.h>

namespace verbd {
namespace {

TEST(UcbSelect, UntriedActionsComeFirst) {
  Rng rng(1);
  std::vector<ActionStat> stats = {{0, 5, 1.0}, {1, 0, 0.0}, {2, 3, 0.5}};
  EXPECT_EQ(ucb_select(stats, 8, 1.0, rng), 1);
}

TEST(UcbSelect, TheBonusIsSubtractedFromTheCost) {
  Rng rng(1);
  // a0: q 5, n 10; a1: q 6, n 1; N = 11.
  // c = 1: a0 → 5 − sqrt(ln 11 / 10) = 4.510; a1 → 6 − sqrt(ln 11) = 4.451:
  // the rarely tried a1 looks cheaper and is explored.
  std::vector<ActionStat> stats = {{0, 10, 5.0}, {1, 1, 6.0}};
  EXPECT_EQ(ucb_select(stats, 11, 1.0, rng), 1);
  // c = 0: pure exploitation takes the cheaper mean.
  EXPECT_EQ(ucb_select(stats, 11, 0.0, rng), 0);
}

TEST(UcbSelect, TiesAreBrokenAtRandomFromTheSeed) {
  std::vector<ActionStat> stats = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  Rng a(7), b(7);
  std::vector<int> seen(3, 0);
  for (int k = 0; k < 60; ++k) {
    const int x = ucb_select(stats, 0, 1.0, a);
    EXPECT_EQ(x, ucb_select(stats, 0, 1.0, b));  // same seed, same draws
    ++seen[static_cast<std::size_t>(x)];
  }
  for (int n : seen) EXPECT_GT(n, 0);
}

TEST(Shaping, TelescopesAlongAPath) {
  // Σ γ^t (c_t + γ h_{t+1} − h_t) = Σ γ^t c_t + γ^T h_T − h_0.
  const double gamma = 0.9;
  const std::vector<double> h = {4, 7, 2, 2, 9, 1};
  double shaped = 0, plain = 0, discount = 1;
  for (std::size_t t = 0; t + 1 < h.size(); ++t) {
    shaped += discount * shaped_cost(1.0, gamma, h[t], h[t + 1]);
    plain += discount * 1.0;
    discount *= gamma;
  }
  EXPECT_NEAR(shaped, plain + discount * h.back() - h.front(), 1e-12);
}

// A line of cells 0..10; actions left, stay, right; reaching cell 7 ends
// the episode at no cost; cell 0 is a trap (cost 100, terminal); every
// other step costs 1. From cell 3 the optimum walks right 4 times.
struct Line {
  using State = int;
  int actions() const { return 3; }
  MdpStep<int> step(int s, int a) const {
    const int next = std::clamp(s + a - 1, 0, 10);
    if (next == 7) return {next, 0.0, true};
    if (next == 0) return {next, 100.0, true};
    return {next, 1.0, false};
  }
  std::uint64_t key(int s) const { return static_cast<std::uint64_t>(s); }
  double potential(int s) const { return std::abs(7 - s); }
};

int walk(const Line& model, UctOptions o, int start, int limit, std::vector<int>* actions = nullptr) {
  Uct<Line> uct(model, o);
  int s = start;
  for (int k = 0; k < limit; ++k) {
    const Decision d = uct.decide(s, limit - k);
    if (actions) actions->push_back(d.action);
    const auto t = model.step(s, d.action);
    s = t.next;
    uct.advance(s);
    if (t.terminal) return k + 1;
  }
  return -1;
}

TEST(Uct, FindsTheKnownOptimumWithAndWithoutShaping) {
  const Line model;
  UctOptions o;
  o.iterations = 300;
  o.max_depth = 12;
  EXPECT_EQ(walk(model, o, 3, 12), 4);
  // Without shaping the costs alone guide it: random rollouts see the goal,
  // and a larger exploration constant matches the trap's cost scale.
  o.shaping = false;
  o.rollout_depth = 12;
  o.exploration = 20;
  o.iterations = 3000;
  const int steps = walk(model, o, 3, 12);
  EXPECT_GE(steps, 4);
  EXPECT_LE(steps, 12);
}

// A corridor 0..200 whose goal (200) lies far beyond any simulation's reach
// from 100: only the potential tells the directions apart.
struct Corridor {
  using State = int;
  int actions() const { return 3; }
  MdpStep<int> step(int s, int a) const {
    const int next = std::clamp(s + a - 1, 0, 200);
    return {next, next == 200 ? 0.0 : 1.0, next == 200};
  }
  std::uint64_t key(int s) const { return static_cast<std::uint64_t>(s); }
  double potential(int s) const { return (200 - s) / 10.0; }
};

TEST(Uct, TheLeafPotentialGuidesWhereNoSimulationReachesTheGoal) {
  const Corridor model;
  UctOptions o;
  o.iterations = 60;
  o.max_depth = 30;
  Uct<Corridor> uct(model, o);
  const Decision d = uct.decide(100, 30);
  // Leaves further right are nearer the goal and look cheaper. (Scoring a
  // leaf as "rest − h" cancelled the shaping term and left all three equal.)
  EXPECT_EQ(d.action, 2);
  EXPECT_LT(d.stats[2].q, d.stats[1].q);
  EXPECT_LT(d.stats[1].q, d.stats[0].q);
}

TEST(Uct, StickyRolloutsAreDeterministicForASeed) {
  const Corridor model;
  UctOptions o;
  o.iterations = 40;
  o.rollout_depth = 10;
  o.rollout_repeat = 0.8;
  o.shaping = false;
  Uct<Corridor> a(model, o), b(model, o);
  const Decision x = a.decide(100, 30), y = b.decide(100, 30);
  EXPECT_EQ(x.action, y.action);
  EXPECT_EQ(x.transitions, y.transitions);
  for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(x.stats[k].q, y.stats[k].q);
}

TEST(Uct, AvoidsTheTrap) {
  const Line model;
  UctOptions o;
  o.iterations = 300;
  Uct<Line> uct(model, o);
  // From cell 1, "left" falls into the trap.
  const Decision d = uct.decide(1, 10);
  EXPECT_NE(d.action, 0);
  EXPECT_GT(d.stats[0].q, d.stats[2].q);
}

TEST(Uct, DeterministicForASeedAndThreadCount) {
  const Line model;
  UctOptions o;
  o.iterations = 50;
  o.exploration = 3.0;  // plenty of random tie-breaks
  for (int threads : {1, 2}) {
    o.threads = threads;
    std::vector<int> a, b;
    walk(model, o, 2, 10, &a);
    walk(model, o, 2, 10, &b);
    EXPECT_EQ(a, b) << threads << " threads";
  }
}

TEST(Uct, CancelStopsTheSearch) {
  const Line model;
  UctOptions o;
  o.iterations = 100000;
  Uct<Line> uct(model, o);
  std::atomic<bool> cancel{true};
  const Decision d = uct.decide(3, 10, &cancel);
  EXPECT_EQ(d.simulations, 0);
}

// Counting up: s → s + a, a in {0, 1, 2}; no state is reachable from a
// larger one.
struct Up {
  using State = int;
  int actions() const { return 3; }
  MdpStep<int> step(int s, int a) const { return {s + a, 1.0, s + a >= 20}; }
  std::uint64_t key(int s) const { return static_cast<std::uint64_t>(s); }
  double potential(int s) const { return 20 - s; }
};

TEST(Uct, AdvanceKeepsTheObservedSubtreeAndDropsTheRest) {
  const Up model;
  UctOptions o;
  o.iterations = 200;
  o.exploration = 5;
  Uct<Up> uct(model, o);
  uct.decide(0, 10);
  const std::size_t before = uct.tree_size();
  uct.advance(2);  // node 1 (and 0) cannot be reached from 2: dropped
  EXPECT_LT(uct.tree_size(), before);
  EXPECT_GT(uct.tree_size(), 0u);
  uct.advance(1000);  // a state the tree never saw: replan afresh
  EXPECT_EQ(uct.tree_size(), 0u);
}

// A bank (0), a bridge (1..3) and the far side (4, the goal). Only "forward"
// (action 0) stays on the bridge; any other action there falls (cost 30,
// terminal). On the bank the other actions wait. Random rollouts fall far
// more often than they cross, so "forward"'s mean cost stays above waiting's
// for a while; but the model is deterministic, and one crossing is a plan.
struct Bridge {
  using State = int;
  bool marks_goal = true;
  int actions() const { return 3; }
  MdpStep<int> step(int s, int a) const {
    if (a != 0) return s == 0 ? MdpStep<int>{0, 1.0, false} : MdpStep<int>{-1, 30.0, true};
    if (s + 1 == 4) return {4, 0.0, true, marks_goal};
    return {s + 1, 1.0, false};
  }
  std::uint64_t key(int s) const { return static_cast<std::uint64_t>(s + 1); }
  double potential(int) const { return 0; }
};

UctOptions bridge_options() {
  UctOptions o;
  o.iterations = 40;
  o.max_depth = 10;
  o.rollout_depth = 10;
  o.shaping = false;
  o.exploration = 1.0;
  return o;
}

// Walks from the bank for up to 10 decisions; returns the state it ends in.
int cross(const Bridge& model, std::vector<Decision>* decisions = nullptr) {
  Uct<Bridge> uct(model, bridge_options());
  int s = 0;
  for (int k = 0; k < 10 && s >= 0 && s < 4; ++k) {
    const Decision d = uct.decide(s, 10 - k);
    if (decisions) decisions->push_back(d);
    s = model.step(s, d.action).next;
    uct.advance(s);
  }
  return s;
}

TEST(Uct, FollowsAPlanThatReachedTheGoalOverTheMeans) {
  Bridge model;
  // Without goals marked, the means decide: "forward" looks dearer than
  // waiting, and the walk waits on the bank to the end.
  model.marks_goal = false;
  Uct<Bridge> by_means(model, bridge_options());
  const Decision m = by_means.decide(0, 10);
  EXPECT_EQ(m.plan_steps, 0);
  EXPECT_GT(m.stats[0].q, m.stats[m.action].q);
  EXPECT_EQ(cross(model), 0);
  // Marked, a crossing found is a plan, followed to the far side: once
  // found, each decision has one step fewer left.
  model.marks_goal = true;
  std::vector<Decision> ds;
  EXPECT_EQ(cross(model, &ds), 4);
  std::size_t first = 0;
  while (first < ds.size() && ds[first].plan_steps == 0) ++first;
  ASSERT_LT(first, ds.size());
  for (std::size_t k = first + 1; k < ds.size(); ++k) EXPECT_EQ(ds[k].plan_steps, ds[k - 1].plan_steps - 1);
  EXPECT_EQ(ds.back().plan_steps, 1);
}

TEST(Uct, APlanGoesOnAlongItsStepsAndIsDroppedOffThem) {
  const Bridge model;
  Uct<Bridge> uct(model, bridge_options());
  ASSERT_EQ(uct.decide(1, 10).plan_steps, 3);  // the only crossing: forward × 3
  std::atomic<bool> stop{true};                // decide without searching
  uct.advance(2);
  const Decision d = uct.decide(2, 9, &stop);
  EXPECT_EQ(d.simulations, 0);
  EXPECT_EQ(d.plan_steps, 2);
  EXPECT_EQ(d.action, 0);
  uct.advance(-1);  // fell: not where the plan's next step leads
  EXPECT_EQ(uct.decide(-1, 8, &stop).plan_steps, 0);
}

}  // namespace
}  // namespace verbd
