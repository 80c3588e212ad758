// WW2D benchmarks (issue 4): Box2D steps per second for a 3-object scene on
// one core, world rebuild from a snapshot, one action through advance(),
// relation extraction per step, the scripted teacher's decision, and the
// scene-derived execution horizon.
// Run: build-sim/tests/bench/bench_sim
#include <benchmark/benchmark.h>

#include <utility>
#include <vector>

#include "bench/tuned_main.h"

#include "core/sim/generator.h"
#include "core/sim/horizon.h"
#include "core/sim/teacher.h"
#include "core/sim/trajectory.h"
#include "core/sim/world.h"

namespace verbd::sim {
namespace {

// The intercept layout of the teacher files: person, enemy, place.
Scene three_objects() {
  Scenario s;
  s.verb = "intercept";
  s.objects = {{"person", ObjectClass::kAgent, {10, 11, -2.356, 0, 0, 0}, kAgentRadius},
               {"enemy", ObjectClass::kAgent, {8, 10, 0, 0, 0, 0}, kAgentRadius},
               {"place", ObjectClass::kObstacle, {14, 10, 0, 0, 0, 0}, kObstacleRadius}};
  return *make_scene(s);
}

// One action = 10 Box2D steps; items = Box2D steps.
void BM_Box2dSteps(benchmark::State& state) {
  init_physics();
  const Scene scene = three_objects();
  World world(scene, initial_snapshot(scene));
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(world.act(all_actions()[k++ % 9]));
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * Physics::kStepsPerAction);
}
BENCHMARK(BM_Box2dSteps);

void BM_Rebuild(benchmark::State& state) {
  init_physics();
  const Scene scene = three_objects();
  WorldSnapshot s = initial_snapshot(scene);
  for (int i = 0; i < 5; ++i) s = advance(scene, s, Action{Action::kForward}).next;
  for (auto _ : state) {
    World world(scene, s);
    benchmark::DoNotOptimize(&world);
  }
}
BENCHMARK(BM_Rebuild);

// The canonical transition: rebuild + one action + snapshot.
void BM_Advance(benchmark::State& state) {
  init_physics();
  const Scene scene = three_objects();
  WorldSnapshot s = initial_snapshot(scene);
  std::size_t k = 0;
  for (auto _ : state) {
    Transition t = advance(scene, s, all_actions()[k++ % 9]);
    benchmark::DoNotOptimize(t.next);
    if (k % 40 == 0) s = initial_snapshot(scene);
    else s = std::move(t.next);
  }
}
BENCHMARK(BM_Advance);

void BM_RelationExtraction(benchmark::State& state) {
  const Scene scene = three_objects();
  SymbolTable symbols;
  const RelationExtractor ex(scene.objects, symbols);
  const WorldSnapshot s0 = initial_snapshot(scene);
  const Transition t = advance(scene, s0, Action{Action::kForward});
  const auto prev = object_states(s0), cur = object_states(t.next);
  for (auto _ : state) benchmark::DoNotOptimize(ex.extract(cur, &prev, &t.outcome.collided));
}
BENCHMARK(BM_RelationExtraction);

void BM_TeacherEpisode(benchmark::State& state) {
  init_physics();
  auto scenario = generate_scenario("go_via", 1, 0);
  const Scene scene = *make_scene(*scenario);
  SymbolTable symbols;
  const RelationExtractor ex(scene.objects, symbols);
  const auto binding = *bind_roles(*scenario, "go_via");
  std::size_t actions = 0;
  for (auto _ : state) {
    auto t = demonstrate(scene, "go_via", binding, ex);
    actions += t->steps.size() - 1;
    benchmark::DoNotOptimize(t);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(actions));
}
BENCHMARK(BM_TeacherEpisode);

// The scene-derived horizon (core/sim/horizon.h) of the hard family's
// scenarios 0…7 of each verb: one teacher episode and its validation each.
// Its time is added to every execution that takes the default horizon.
void BM_SceneHorizonHard(benchmark::State& state) {
  init_physics();
  std::vector<std::pair<Scenario, RoleBinding>> scenes;
  for (const VerbInfo& v : verbs()) {
    for (std::uint64_t i = 0; i < 8; ++i) {
      Scenario s = *generate_scenario(v.name, 1, i, ScenarioFamily::kHard);
      RoleBinding b = *bind_roles(s, v.name);
      scenes.emplace_back(std::move(s), std::move(b));
    }
  }
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& [s, b] = scenes[k++ % scenes.size()];
    benchmark::DoNotOptimize(scene_horizon(s, s.verb, b));
  }
}
BENCHMARK(BM_SceneHorizonHard);

}  // namespace
}  // namespace verbd::sim

int main(int argc, char** argv) { return verbd::bench::tuned_main(argc, argv); }
