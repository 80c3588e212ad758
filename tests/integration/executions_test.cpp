// Scenarios and execution jobs over HTTP against the real daemon: scenario
// sets from YAML and JSON, an execution followed over SSE to its label
// (with Last-Event-ID resumption), cancelling a running job, bad input with
// the field named, a full queue (429 + Retry-After), and a job interrupted
// by SIGTERM that the next start runs again to a label.
//
// The go model is learned from demonstrations the simulator's teacher
// produces on obstacle-free layouts, posted as "states" traces.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <thread>

#include "core/sim/horizon.h"
#include "core/sim/scenario.h"
#include "shared_daemon.h"
#include "support/open_field.h"
#include "support/teacher_states.h"

namespace verbd::testing {
namespace {

using verbd::testing::open_field;

// Creates verb go with teacher demonstrations and one scenario set holding
// the easy layout; returns the set's id.
std::int64_t set_up_go(httplib::Client& c) {
  EXPECT_EQ(post(c, "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}}).status, 201);
  const std::vector<std::pair<double, double>> layouts = {{2, 0}, {3, 1}, {2.5, -1.5}, {1, 2}, {-2, 1}, {0, -3}};
  for (const auto& [dx, dy] : layouts) {
    auto d = post(c, waiting("/v1/verbs/go/demonstrations"),
                  {{"label", "success"}, {"binding", {{"agent", "person"}, {"place", "place"}}},
                   {"trace", {{"states", teacher_states(open_field(dx, dy))}}}});
    EXPECT_EQ(d.status, 201) << d.body.dump();
  }
  auto s = post(c, "/v1/scenarios",
                {{"name", "open"}, {"scenarios", {sim::scenario_to_json(open_field(2, 0)),
                                                  sim::scenario_to_json(open_field(3, 2))}}});
  EXPECT_EQ(s.status, 201) << s.body.dump();
  return s.body.value("id", std::int64_t{0});
}

struct Event {
  std::int64_t id = 0;
  std::string name;
  json data;
};

std::vector<Event> parse_events(const std::string& text) {
  std::vector<Event> out;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const auto end = text.find("\n\n", pos);
    const std::string block = text.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    pos = end == std::string::npos ? text.size() : end + 2;
    Event e;
    std::size_t p = 0;
    while (p < block.size()) {
      const auto nl = block.find('\n', p);
      const std::string line = block.substr(p, nl == std::string::npos ? std::string::npos : nl - p);
      p = nl == std::string::npos ? block.size() : nl + 1;
      if (line.rfind("id: ", 0) == 0) e.id = std::stoll(line.substr(4));
      else if (line.rfind("event: ", 0) == 0) e.name = line.substr(7);
      else if (line.rfind("data: ", 0) == 0) e.data = json::parse(line.substr(6), nullptr, false);
    }
    if (!e.name.empty()) out.push_back(std::move(e));
  }
  return out;
}

// Reads a job's events until the server ends the stream.
std::vector<Event> read_events(const Daemon& d, const std::string& path, const httplib::Headers& h = {},
                               int* status = nullptr) {
  auto c = d.client();
  c->set_read_timeout(60, 0);
  std::string text;
  auto res = c->Get(path, h, [&](const char* data, std::size_t n) {
    text.append(data, n);
    return true;
  });
  if (status) *status = res ? res->status : 0;
  return parse_events(text);
}

std::string status_of(const json& j) { return j.value("status", std::string()); }

class ExecutionsTest : public SharedDaemonTest<ExecutionsTest> {
 protected:
  static void SetUpTestSuite() {
    ASSERT_TRUE(start_daemon("executions", {"--workers", "1", "--execution-queue", "8"}));
    auto c = daemon_->client();
    set_ = set_up_go(*c);
    ASSERT_GT(set_, 0);
  }
  static inline std::int64_t set_ = 0;
};

TEST_F(ExecutionsTest, AnExecutionFollowedOverSseReachesItsLabel) {
  auto c = daemon_->client();
  auto job = post(*c, "/v1/verbs/go/executions", {{"scenario", set_}, {"seed", 7}});
  ASSERT_EQ(job.status, 202) << job.body.dump();
  const auto id = job.body["id"].get<std::int64_t>();
  EXPECT_EQ(job.headers.find("Location")->second, "/v1/executions/" + std::to_string(id));
  EXPECT_EQ(job.body["binding"], json({{"agent", "person"}, {"place", "place"}}));  // from the layout
  EXPECT_EQ(job.body["planner"], "uct");
  EXPECT_EQ(job.body["index"], 0);
  EXPECT_TRUE(job.body["label"].is_null());

  const std::string events_path = "/v1/executions/" + std::to_string(id) + "/events";
  int status = 0;
  const auto events = read_events(*daemon_, events_path, {}, &status);
  EXPECT_EQ(status, 200);
  ASSERT_GE(events.size(), 4u);
  EXPECT_EQ(events.front().name, "queued");
  EXPECT_EQ(events[1].name, "started");
  for (std::size_t i = 0; i < events.size(); ++i) EXPECT_EQ(events[i].id, static_cast<std::int64_t>(i + 1));
  const std::int32_t easy_horizon =
      sim::scene_horizon(open_field(2, 0), "go", {{"agent", "person"}, {"place", "place"}})->max_actions;
  std::size_t progress = 0;
  for (const auto& e : events) {
    if (e.name != "progress") continue;
    ++progress;
    EXPECT_EQ(e.data["actions"], progress);
    EXPECT_EQ(e.data["max_actions"], easy_horizon);  // no max_actions: the scene's
    EXPECT_TRUE(e.data["action"].is_string()) << e.data.dump();
    EXPECT_GE(e.data["planning_seconds"].get<double>(), 0.0);
    // The poses after the action, one per object of the layout (a live view draws them).
    ASSERT_EQ(e.data["objects"].size(), 2u) << e.data.dump();
    EXPECT_EQ(e.data["objects"][0]["name"], "person");
    EXPECT_EQ(e.data["objects"][1]["name"], "place");
    EXPECT_TRUE(e.data["objects"][0]["x"].is_number() && e.data["objects"][0]["heading"].is_number());
  }
  EXPECT_GE(progress, 1u);
  const Event& last = events.back();
  ASSERT_EQ(last.name, "succeeded") << last.data.dump();
  EXPECT_EQ(last.data["label"], "success") << last.data.dump();
  EXPECT_EQ(last.data["accepted"], true);

  auto got = get(*c, "/v1/executions/" + std::to_string(id));
  ASSERT_EQ(got.status, 200);
  EXPECT_EQ(got.body["status"], "succeeded");
  EXPECT_EQ(got.body["label"], "success");
  EXPECT_EQ(got.body["progress"]["actions"], progress);
  EXPECT_GT(got.body["planning_seconds"].get<double>(), 0.0);
  EXPECT_GT(got.body["model_version"].get<int>(), 0);
  EXPECT_TRUE(got.body["finished_at"].is_string());
  const json& traj = got.body["trajectory"];
  ASSERT_EQ(traj["steps"].size(), progress + 1);
  EXPECT_EQ(traj["objects"][0]["name"], "person");
  const json& final_step = traj["steps"].back();
  EXPECT_TRUE(final_step["objects"][0].contains("x") && final_step["objects"][0].contains("heading"));
  const auto last_progress = std::find_if(events.rbegin(), events.rend(), [](const Event& e) { return e.name == "progress"; });
  ASSERT_NE(last_progress, events.rend());
  EXPECT_DOUBLE_EQ(last_progress->data["objects"][0]["x"].get<double>(), final_step["objects"][0]["x"].get<double>());
  EXPECT_DOUBLE_EQ(last_progress->data["objects"][0]["y"].get<double>(), final_step["objects"][0]["y"].get<double>());
  EXPECT_NE(final_step["state"].dump().find("Collision(person,place)"), std::string::npos) << final_step.dump();

  // Resumption: after event 2, the rest (the log is kept after the end).
  const auto resumed = read_events(*daemon_, events_path, {{"Last-Event-ID", "2"}});
  ASSERT_EQ(resumed.size(), events.size() - 2);
  EXPECT_EQ(resumed.front().id, 3);
  EXPECT_EQ(resumed.back().name, "succeeded");

  // Listed, filtered, and counted in /metrics.
  auto list = get(*c, "/v1/executions?verb=go&status=succeeded");
  ASSERT_EQ(list.status, 200);
  bool listed = false;
  for (const auto& e : list.body["executions"]) listed |= e["id"] == id;
  EXPECT_TRUE(listed);
  auto metrics = c->Get("/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_NE(metrics->body.find("verbd_executions{status=\"succeeded\"}"), std::string::npos);
  EXPECT_NE(metrics->body.find("verbd_execution_queue_capacity 8"), std::string::npos);
  // Finished jobs cannot be cancelled.
  expect_problem(post(*c, "/v1/executions/" + std::to_string(id) + ":cancel", json::object()), 409);
}

TEST_F(ExecutionsTest, CancellingARunningJobStopsIt) {
  auto c = daemon_->client();
  auto job = post(*c, "/v1/verbs/go/executions", {{"scenario", set_}, {"index", 1}, {"iterations", 2000000}});
  ASSERT_EQ(job.status, 202) << job.body.dump();
  const std::string path = "/v1/executions/" + std::to_string(job.body["id"].get<std::int64_t>());
  wait_for(*c, path, [](const json& j) { return status_of(j) == "running"; });
  auto cancel = post(*c, path + ":cancel", json::object());
  ASSERT_EQ(cancel.status, 202) << cancel.body.dump();
  EXPECT_EQ(cancel.body["cancel_requested"], true);
  const json done = wait_for(*c, path, [](const json& j) { return status_of(j) == "cancelled"; }, 30);
  EXPECT_EQ(done["status"], "cancelled");
  EXPECT_LT(done["progress"]["actions"].get<int>(), 30);
  const auto events = read_events(*daemon_, path + "/events");
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().name, "cancelled");
  expect_problem(post(*c, path + ":cancel", json::object()), 409);
}

TEST_F(ExecutionsTest, ScenariosFromYamlAndJsonWithTheFieldNamedOnErrors) {
  auto c = daemon_->client();
  const std::string yaml =
      "start:\n"
      "  - name: person\n    className: agent\n    attributes: {x: 50, y: 50, heading: 0}\n"
      "  - name: place\n    className: obstacle\n    attributes: {x: 60, y: 50, radius: 0.5}\n"
      "actions: [person 1000, person 1000]\n"
      "---\n"
      "start:\n"
      "  - name: person\n    className: agent\n    attributes: {x: 20, y: 20, heading: 2}\n"
      "  - name: place\n    className: obstacle\n    attributes: {x: 20, y: 40, radius: 0.5}\n"
      "actions: []\n";
  auto made = post_raw(*c, "/v1/scenarios?name=teacher&verb=go", yaml, "application/yaml");
  ASSERT_EQ(made.status, 201) << made.body.dump();
  EXPECT_EQ(made.body["scenarios"], 2);
  EXPECT_EQ(made.body["name"], "teacher");
  const auto id = made.body["id"].get<std::int64_t>();
  EXPECT_EQ(made.headers.find("Location")->second, "/v1/scenarios/" + std::to_string(id));
  auto got = get(*c, "/v1/scenarios/" + std::to_string(id));
  ASSERT_EQ(got.status, 200);
  ASSERT_EQ(got.body["scenarios"].size(), 2u);
  EXPECT_DOUBLE_EQ(got.body["scenarios"][0]["objects"][1]["x"].get<double>(), 12.0);  // 60 × 0.2 m
  EXPECT_EQ(got.body["scenarios"][0]["verb"], "go");
  auto listed = get(*c, "/v1/scenarios?page_size=1");
  ASSERT_EQ(listed.status, 200);
  EXPECT_EQ(listed.body["scenario_sets"].size(), 1u);
  EXPECT_TRUE(listed.body["next_page_token"].is_string());
  // A single JSON scenario object is a set of one.
  auto one = post(*c, "/v1/scenarios", sim::scenario_to_json(open_field(1, 1)));
  ASSERT_EQ(one.status, 201) << one.body.dump();
  EXPECT_EQ(one.body["scenarios"], 1);

  // Bad input.
  auto broken = post_raw(*c, "/v1/scenarios", "start: [\n  - {name: person", "text/yaml");
  expect_problem(broken, 400);
  EXPECT_NE(broken.body["detail"].get<std::string>().find("line"), std::string::npos) << broken.body.dump();
  std::string bad_x = yaml;
  bad_x.replace(bad_x.rfind("x: 20, y: 20"), 5, "x: abc");
  expect_problem(post_raw(*c, "/v1/scenarios", bad_x, "application/yaml"), 422, "scenarios[1].start[0].attributes.x");
  json outside = sim::scenario_to_json(open_field(2, 0));
  outside["objects"][0]["x"] = 99.0;
  expect_problem(post(*c, "/v1/scenarios", {{"scenarios", {sim::scenario_to_json(open_field(2, 0)), outside}}}), 422,
                 "scenarios[1].objects[0].x");
  // A finite heading or velocity too large for the simulator's floats made
  // Box2D abort the process when the set was executed; it is refused at the
  // upload (and by every later path into a world).
  for (const char* field : {"heading", "vx", "vy", "omega"}) {
    json huge = sim::scenario_to_json(open_field(2, 0));
    huge["objects"][0][field] = 1e300;
    const auto refused = post(*c, "/v1/scenarios", {{"scenarios", {huge}}});
    expect_problem(refused, 422, std::string("scenarios[0].objects[0].") + field);
    EXPECT_NE(refused.body["detail"].get<std::string>().find("must be between"), std::string::npos)
        << refused.body.dump();
  }
  std::string spinning = yaml;
  spinning.replace(spinning.rfind("heading: 2"), 10, "heading: 2, vtheta: 1e39");
  expect_problem(post_raw(*c, "/v1/scenarios", spinning, "application/yaml"), 422,
                 "scenarios[1].start[0].attributes.vtheta");
  expect_problem(post(*c, "/v1/scenarios", {{"scenarios", json::array()}}), 422, "scenarios");
  expect_problem(post(*c, "/v1/scenarios", {{"scenarios", 3}}), 422, "scenarios");
  expect_problem(post_raw(*c, "/v1/scenarios", "<xml/>", "application/xml"), 415);
  expect_problem(get(*c, "/v1/scenarios/999"), 404, "id");
}

TEST_F(ExecutionsTest, RetriesWithAnIdempotencyKeyReplayTheFirstAnswer) {
  auto c = daemon_->client();
  const json body = {{"scenario", set_}, {"iterations", 50}, {"seed", 11}};
  auto first = post(*c, "/v1/verbs/go/executions", body, {{"Idempotency-Key", "exec-retry-1"}});
  ASSERT_EQ(first.status, 202) << first.body.dump();
  auto again = post(*c, "/v1/verbs/go/executions", body, {{"Idempotency-Key", "exec-retry-1"}});
  ASSERT_EQ(again.status, 202) << again.body.dump();
  EXPECT_EQ(again.body["id"], first.body["id"]) << "a retry queues no second job";
  EXPECT_EQ(again.headers.find("Idempotency-Replayed")->second, "true");
  EXPECT_EQ(again.headers.find("Location")->second, first.headers.find("Location")->second);
  expect_problem(post(*c, "/v1/verbs/go/executions", {{"scenario", set_}, {"seed", 12}}, {{"Idempotency-Key", "exec-retry-1"}}),
                 422, "Idempotency-Key");
  // Scenario sets too.
  const json sets = {{"name", "retry"}, {"scenarios", {sim::scenario_to_json(open_field(1, 1))}}};
  auto s1 = post(*c, "/v1/scenarios", sets, {{"Idempotency-Key", "set-retry-1"}});
  ASSERT_EQ(s1.status, 201) << s1.body.dump();
  auto s2 = post(*c, "/v1/scenarios", sets, {{"Idempotency-Key", "set-retry-1"}});
  ASSERT_EQ(s2.status, 201) << s2.body.dump();
  EXPECT_EQ(s2.body["id"], s1.body["id"]);
  EXPECT_EQ(s2.body["verbs"], s1.body["verbs"]);
  EXPECT_EQ(s2.headers.find("Idempotency-Replayed")->second, "true");
}

TEST_F(ExecutionsTest, BadExecutionRequestsNameTheField) {
  auto c = daemon_->client();
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "untaught"}, {"roles", {"agent", "place"}}}).status, 201);
  const json ok = {{"scenario", set_}};
  auto with = [&](const json& patch) {
    json j = ok;
    j.merge_patch(patch);
    return j;
  };
  expect_problem(post(*c, "/v1/verbs/nope/executions", ok), 404, "verb");
  expect_problem(post(*c, "/v1/verbs/go/executions", with({{"scenario", 999}})), 404, "scenario");
  expect_problem(post(*c, "/v1/verbs/go/executions", with({{"scenario", "x"}})), 422, "scenario");
  expect_problem(post(*c, "/v1/verbs/go/executions", json::object()), 422, "scenario");
  expect_problem(post(*c, "/v1/verbs/go/executions", with({{"index", 2}})), 422, "index");
  expect_problem(post(*c, "/v1/verbs/go/executions", with({{"index", -1}})), 422, "index");
  expect_problem(post(*c, "/v1/verbs/go/executions", with({{"binding", {{"place", "garage"}}}})), 422, "binding.place");
  expect_problem(post(*c, "/v1/verbs/go/executions", with({{"binding", {{"enemy", "place"}}}})), 422, "binding.enemy");
  // The planner drives the scenario's controlled agent: go's agent must be it.
  expect_problem(post(*c, "/v1/verbs/go/executions", with({{"binding", {{"agent", "place"}, {"place", "person"}}}})), 422,
                 "binding.agent");
  expect_problem(post(*c, "/v1/verbs/go/executions", with({{"planner", "greedy"}})), 422, "planner");
  expect_problem(post(*c, "/v1/verbs/go/executions", with({{"iterations", 0}})), 422, "iterations");
  expect_problem(post(*c, "/v1/verbs/go/executions", with({{"max_actions", 5000}})), 422, "max_actions");
  expect_problem(post(*c, "/v1/verbs/go/executions", with({{"speed", 1}})), 422, "speed");
  auto untaught = post(*c, "/v1/verbs/untaught/executions", with({{"binding", {{"agent", "person"}, {"place", "place"}}}}));
  expect_problem(untaught, 409);
  EXPECT_NE(untaught.body["detail"].get<std::string>().find("success"), std::string::npos);
  expect_problem(get(*c, "/v1/executions/987654"), 404, "id");
  expect_problem(get(*c, "/v1/executions/987654/events"), 404, "id");
  expect_problem(post(*c, "/v1/executions/987654:cancel", json::object()), 404, "id");
  expect_problem(get(*c, "/v1/executions?status=done"), 422, "status");
  expect_problem(get(*c, "/v1/executions?verb=nope"), 404, "verb");
  expect_problem(post_raw(*c, "/v1/verbs/go/executions", "{", "application/json"), 400);
}

// A daemon of its own with one worker and a queue of one.
TEST(ExecutionQueue, AFullQueueAnswers429WithRetryAfter) {
  const std::string dir = temp_dir("queue");
  {
    Daemon d(dir + "/verbd.db", {"--workers", "1", "--execution-queue", "1"});
    ASSERT_TRUE(d.start());
    auto c = d.client();
    const auto set = set_up_go(*c);
    const json slow = {{"scenario", set}, {"iterations", 2000000}};
    auto a = post(*c, "/v1/verbs/go/executions", slow);
    ASSERT_EQ(a.status, 202) << a.body.dump();
    const std::string pa = "/v1/executions/" + std::to_string(a.body["id"].get<std::int64_t>());
    wait_for(*c, pa, [](const json& j) { return status_of(j) == "running"; });
    auto b = post(*c, "/v1/verbs/go/executions", slow);
    ASSERT_EQ(b.status, 202) << b.body.dump();
    EXPECT_EQ(b.body["status"], "queued");
    auto full = post(*c, "/v1/verbs/go/executions", slow);
    expect_problem(full, 429);
    EXPECT_EQ(full.headers.count("Retry-After"), 1u);
    // A queued job is cancelled at once; then there is room again.
    const std::string pb = "/v1/executions/" + std::to_string(b.body["id"].get<std::int64_t>());
    auto cb = post(*c, pb + ":cancel", json::object());
    ASSERT_EQ(cb.status, 202) << cb.body.dump();
    EXPECT_EQ(cb.body["status"], "cancelled");
    auto again = post(*c, "/v1/verbs/go/executions", slow);
    ASSERT_EQ(again.status, 202) << again.body.dump();
    EXPECT_EQ(d.terminate(), 0);
  }
  std::filesystem::remove_all(dir);
}

// SIGTERM while a job runs: it is stored as interrupted (on SQLite; on a
// shared PostgreSQL store it is handed back at once, queued with attempt 2,
// for any worker), and the next start runs it again (attempt 2) to a label.
TEST(ExecutionRestart, AnInterruptedJobRunsAgainAtTheNextStart) {
  const std::string dir = temp_dir("restart");
  const std::string db = dir + "/verbd.db";
  std::string path;
  {
    Daemon d(db, {"--workers", "1"});
    ASSERT_TRUE(d.start());
    auto c = d.client();
    const auto set = set_up_go(*c);
    auto job = post(*c, "/v1/verbs/go/executions", {{"scenario", set}, {"iterations", 40000}, {"seed", 3}});
    ASSERT_EQ(job.status, 202) << job.body.dump();
    path = "/v1/executions/" + std::to_string(job.body["id"].get<std::int64_t>());
    wait_for(*c, path, [](const json& j) { return status_of(j) == "running" && j["progress"]["actions"].get<int>() >= 1; });
    EXPECT_EQ(d.terminate(), 0);
  }
  if (pg_test_cluster()) {  // The stored record, read while no server runs: handed back.
    EXPECT_EQ(pg_value(daemon_db(db), "SELECT status || ' ' || attempts FROM executions"), "queued 2");
  } else {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open_v2(db.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
    sqlite3_stmt* q = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(raw, "SELECT status, attempts FROM executions", -1, &q, nullptr), SQLITE_OK);
    ASSERT_EQ(sqlite3_step(q), SQLITE_ROW);
    EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(q, 0)), "interrupted");
    EXPECT_EQ(sqlite3_column_int(q, 1), 1);
    sqlite3_finalize(q);
    sqlite3_close(raw);
  }
  {
    Daemon d(db, {"--workers", "1"});
    ASSERT_TRUE(d.start());
    auto c = d.client();
    const json first = get(*c, path).body;
    EXPECT_EQ(first["attempts"], 2) << first.dump();
    EXPECT_TRUE(status_of(first) == "queued" || status_of(first) == "running" || status_of(first) == "succeeded")
        << first.dump();
    const json done = wait_for(*c, path, [](const json& j) { return status_of(j) == "succeeded"; }, 120);
    EXPECT_EQ(done["label"], "success") << done.dump();
    EXPECT_EQ(done["attempts"], 2);
    EXPECT_EQ(d.terminate(), 0);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace verbd::testing

namespace verbd::testing {
namespace {

// A daemon that keeps the logs of the last two finished executions.
// A job without max_actions runs for the scene's horizon and says so (the
// place 8 m behind the agent: twice the teacher's actions, above 30); with
// max_actions, the request's wins.
TEST_F(ExecutionsTest, AJobWithoutMaxActionsRunsForTheScenesHorizon) {
  auto c = daemon_->client();
  auto s = post(*c, "/v1/scenarios", {{"name", "far"}, {"scenarios", {sim::scenario_to_json(open_field(-8, 0))}}});
  ASSERT_EQ(s.status, 201) << s.body.dump();
  const auto horizon = sim::scene_horizon(open_field(-8, 0), "go", {{"agent", "person"}, {"place", "place"}});
  ASSERT_TRUE(horizon.ok());
  ASSERT_EQ(horizon->rule, sim::HorizonRule::kTeacher);
  ASSERT_GT(horizon->max_actions, 30);

  auto job = post(*c, "/v1/verbs/go/executions", {{"scenario", s.body["id"]}, {"iterations", 10}});
  ASSERT_EQ(job.status, 202) << job.body.dump();
  const std::string path = "/v1/executions/" + std::to_string(job.body["id"].get<std::int64_t>());
  const auto events = read_events(*daemon_, path + "/events");
  ASSERT_FALSE(events.empty());
  std::size_t progress = 0;
  for (const auto& e : events) {
    if (e.name != "progress") continue;
    ++progress;
    EXPECT_EQ(e.data["max_actions"], horizon->max_actions) << e.data.dump();
  }
  EXPECT_GE(progress, 1u);
  auto got = get(*c, path);
  ASSERT_EQ(got.status, 200);
  EXPECT_EQ(got.body["status"], "succeeded") << got.body.dump();
  EXPECT_EQ(got.body["max_actions"], horizon->max_actions);
  EXPECT_EQ(got.body["progress"]["max_actions"], horizon->max_actions);
  EXPECT_LE(got.body["progress"]["actions"].get<int>(), horizon->max_actions);

  auto capped = post(*c, "/v1/verbs/go/executions", {{"scenario", s.body["id"]}, {"iterations", 10}, {"max_actions", 3}});
  ASSERT_EQ(capped.status, 202) << capped.body.dump();
  EXPECT_EQ(capped.body["max_actions"], 3);
  const std::string capped_path = "/v1/executions/" + std::to_string(capped.body["id"].get<std::int64_t>());
  wait_for(*c, capped_path, [](const json& j) { return status_of(j) != "queued" && status_of(j) != "running"; });
  auto done = get(*c, capped_path);
  EXPECT_EQ(done.body["max_actions"], 3);
  EXPECT_LE(done.body["progress"]["actions"].get<int>(), 3);
}

class KeptLogsTest : public SharedDaemonTest<KeptLogsTest> {
 protected:
  static void SetUpTestSuite() {
    ASSERT_TRUE(start_daemon("kept-logs", {"--workers", "1", "--kept-execution-logs", "2"}));
    auto c = daemon_->client();
    set_ = set_up_go(*c);
    ASSERT_GT(set_, 0);
  }
  // Runs a short job to its end; its path.
  static std::string run_short_job(httplib::Client& c) {
    auto job = post(c, "/v1/verbs/go/executions", {{"scenario", set_}, {"iterations", 10}, {"max_actions", 3}});
    EXPECT_EQ(job.status, 202) << job.body.dump();
    const std::string path = "/v1/executions/" + std::to_string(job.body.value("id", std::int64_t{0}));
    wait_for(c, path, [](const json& j) { return status_of(j) != "queued" && status_of(j) != "running"; });
    return path;
  }
  static inline std::int64_t set_ = 0;
};

TEST_F(KeptLogsTest, TheOldestFinishedLogPastTheCountIsEvictedWithAProblem) {
  VERBD_SQLITE_ONLY("the in-memory logs' eviction; a shared store keeps the events in the database, trimmed to "
                         "--kept-execution-logs every 16 job ends and then told from the job's record");
  auto c = daemon_->client();
  const std::string first = run_short_job(*c);
  const std::string second = run_short_job(*c);
  const std::string third = run_short_job(*c);
  // The first log is evicted; its record still has the outcome. The job's
  // outcome is stored before its log is retired, so the eviction may follow
  // the third job's "succeeded" by a moment.
  auto evicted = wait_for_status(*c, first + "/events", 410);
  expect_problem(evicted, 410);
  EXPECT_EQ(evicted.body.value("type", std::string()), "urn:verbd:problem:execution-log-evicted") << evicted.body.dump();
  EXPECT_NE(evicted.body.value("detail", std::string()).find("--kept-execution-logs"), std::string::npos)
      << evicted.body.dump();
  EXPECT_EQ(get(*c, first).status, 200);
  // The last two are kept, with every event.
  for (const auto& path : {second, third}) {
    int status = 0;
    const auto events = read_events(*daemon_, path + "/events", {}, &status);
    EXPECT_EQ(status, 200);
    ASSERT_GE(events.size(), 3u);
    EXPECT_EQ(events.front().name, "queued");
  }
  auto metrics = c->Get("/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_NE(metrics->body.find("verbd_kept_execution_logs 2\n"), std::string::npos) << metrics->body;
  // An unknown id is still 404.
  expect_problem(get(*c, "/v1/executions/999999/events"), 404);
}

TEST(KeptLogBytes, ALogOverTheByteBoundIsEvicted) {
  VERBD_SQLITE_ONLY("--kept-execution-log-bytes bounds the in-memory logs; a shared store keeps the events in the "
                         "database");
  const auto dir = std::filesystem::temp_directory_path() / ("verbd-kept-bytes-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    // 100 bytes: less than any finished log, so none is kept.
    Daemon d((dir / "v.db").string(), {"--workers", "1", "--kept-execution-log-bytes", "100"});
    ASSERT_TRUE(d.start());
    auto c = d.client();
    const auto set = set_up_go(*c);
    auto job = post(*c, "/v1/verbs/go/executions", {{"scenario", set}, {"iterations", 10}, {"max_actions", 3}});
    ASSERT_EQ(job.status, 202) << job.body.dump();
    const std::string path = "/v1/executions/" + std::to_string(job.body.value("id", std::int64_t{0}));
    wait_for(*c, path, [](const json& j) { return status_of(j) != "queued" && status_of(j) != "running"; });
    // Retired just after the outcome is stored, so polled.
    auto evicted = wait_for_status(*c, path + "/events", 410);
    expect_problem(evicted, 410);
    EXPECT_NE(evicted.body.value("detail", std::string()).find("--kept-execution-log-bytes"), std::string::npos)
        << evicted.body.dump();
    auto metrics = c->Get("/metrics");
    ASSERT_TRUE(metrics);
    EXPECT_NE(metrics->body.find("verbd_kept_execution_log_bytes 0\n"), std::string::npos) << metrics->body;
    EXPECT_EQ(d.terminate(), 0);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace verbd::testing
