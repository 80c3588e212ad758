// Teaching over HTTP (issue #7 §2c) against the real daemon: a verb taught
// from nothing, one episode at a time — the robot performs the verb with
// its current model (the first time with an empty one), its trace becomes
// an unlabelled robot demonstration, the validator labels it on request
// (PUT …/label?auto=true), the teacher posts its own demonstration of the
// scenario — and GET /v1/verbs/{verb}/episodes draws the learning curve.
// Also the bad input of these routes, with the field named, and
// clients/curl/teach.sh driving a whole trajectory.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <thread>

#include "core/sim/scenario.h"
#include "shared_daemon.h"
#include "support/open_field.h"
#include "support/run_binary.h"
#include "support/teacher_states.h"

namespace verbd::testing {
namespace {

json wait_until_finished(httplib::Client& c, const std::string& path) {
  return wait_for(
      c, path,
      [](const json& j) {
        const std::string s = j.value("status", std::string());
        return s != "queued" && s != "running";
      },
      120);
}

class EpisodesTest : public SharedDaemonTest<EpisodesTest> {
 protected:
  static void SetUpTestSuite() {
    ASSERT_TRUE(start_daemon("episodes", {"--workers", "1"}));
    auto c = daemon_->client();
    auto s = post(*c, "/v1/scenarios",
                  {{"name", "open"}, {"scenarios", {sim::scenario_to_json(open_field(2, 0)), sim::scenario_to_json(open_field(3, 0.5)),
                                                    sim::scenario_to_json(open_field(-2, 2))}}});
    ASSERT_EQ(s.status, 201) << s.body.dump();
    set_ = s.body["id"].get<std::int64_t>();
  }
  // One episode on scenario `index`: run, auto-label the robot's trace, post
  // the teacher's demonstration. Returns the finished episode's execution.
  static json episode(httplib::Client& c, const std::string& verb, int index) {
    auto job = post(c, "/v1/verbs/" + verb + "/episodes", {{"scenario", set_}, {"index", index}, {"iterations", 500}});
    EXPECT_EQ(job.status, 202) << job.body.dump();
    EXPECT_EQ(job.body["episode"], true);
    const std::string path = job.headers.find("Location")->second;
    const json done = wait_until_finished(c, path);
    EXPECT_EQ(done["status"], "succeeded") << done.dump();
    EXPECT_TRUE(done["demonstration"].is_number_integer()) << done.dump();
    const auto demo = done["demonstration"].get<std::int64_t>();
    auto labelled = to_answer(c.Put("/v1/demonstrations/" + std::to_string(demo) + "/label?auto=true", "", "application/json"));
    EXPECT_EQ(labelled.status, 200) << labelled.body.dump();
    EXPECT_EQ(labelled.body["label"], done["label"]) << "the validator labels the stored trace as it labelled the run";
    EXPECT_EQ(labelled.body["labelled_by"], "validator");
    const std::vector<std::pair<double, double>> layouts = {{2, 0}, {3, 0.5}, {-2, 2}};
    auto teacher = post(c, waiting("/v1/verbs/" + verb + "/demonstrations"),
                        {{"label", "success"},
                         {"binding", {{"agent", "person"}, {"place", "place"}}},
                         {"scenario", "scenarios/" + std::to_string(set_) + "#" + std::to_string(index)},
                         {"trace", {{"states", teacher_states(open_field(layouts[index].first, layouts[index].second))}}}});
    EXPECT_EQ(teacher.status, 201) << teacher.body.dump();
    return done;
  }
  static inline std::int64_t set_ = 0;
};

TEST_F(EpisodesTest, AVerbTaughtFromNothingOneEpisodeAtATime) {
  auto c = daemon_->client();
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}}).status, 201);

  // Episode 1 runs on an empty model: no Verb FSM yet (a plain execution would be refused).
  expect_problem(post(*c, "/v1/verbs/go/executions", {{"scenario", set_}}), 409);
  const json first = episode(*c, "go", 0);
  EXPECT_EQ(first["model_version"], 0) << first.dump();

  // The robot's trace is a robot demonstration of the scenario, as object tracks.
  const auto demo_id = first["demonstration"].get<std::int64_t>();
  auto demo = get(*c, "/v1/demonstrations/" + std::to_string(demo_id));
  ASSERT_EQ(demo.status, 200);
  EXPECT_EQ(demo.body["source"], "robot");
  EXPECT_EQ(demo.body["trace_format"], "tracks");
  EXPECT_EQ(demo.body["binding"], json({{"agent", "person"}, {"place", "place"}}));
  EXPECT_EQ(demo.body["scenario"], "scenarios/" + std::to_string(set_) + "#0");
  ASSERT_TRUE(demo.body["trace"].contains("tracks")) << demo.body.dump();
  EXPECT_EQ(demo.body["trace"]["tracks"]["frames"].size(), first["trajectory"]["steps"].size());
  // Uploading that trace gives the same relational form: the stored one is what the planner saw.
  auto again = post(*c, waiting("/v1/verbs/go/demonstrations"), {{"source", "robot"}, {"binding", demo.body["binding"]},
                                                         {"trace", demo.body["trace"]}});
  ASSERT_EQ(again.status, 201) << again.body.dump();
  EXPECT_EQ(again.body["steps"], demo.body["steps"]);
  EXPECT_EQ(again.body["fluents"], demo.body["fluents"]);
  ASSERT_EQ(del(*c, waiting("/v1/demonstrations/" + std::to_string(again.body["id"].get<std::int64_t>()))).status, 204);

  // Episodes 2 and 3 run on the model learned so far and reach the place: the
  // second layout is like the first, the third needs the two demonstrations.
  const json second = episode(*c, "go", 1);
  EXPECT_GT(second["model_version"].get<int>(), 0);
  EXPECT_EQ(second["label"], "success") << second.dump();
  const json third = episode(*c, "go", 2);
  EXPECT_EQ(third["label"], "success") << third.dump();

  // The learning curve: every episode with the run's label and its demonstration's.
  auto list = get(*c, "/v1/verbs/go/episodes");
  ASSERT_EQ(list.status, 200) << list.body.dump();
  const json& eps = list.body["episodes"];
  ASSERT_EQ(eps.size(), 3u);
  for (std::size_t k = 0; k < eps.size(); ++k) {
    EXPECT_EQ(eps[k]["index"], k);
    EXPECT_EQ(eps[k]["status"], "succeeded");
    EXPECT_EQ(eps[k]["scenario_ref"], "scenarios/" + std::to_string(set_) + "#" + std::to_string(k));
    EXPECT_TRUE(eps[k]["label"].is_string());
    EXPECT_EQ(eps[k]["demonstration"]["label"], eps[k]["label"]);
    // No max_actions given: the scene's horizon, as the execution reports it.
    ASSERT_TRUE(eps[k]["max_actions"].is_number_integer()) << eps[k].dump();
    EXPECT_GE(eps[k]["max_actions"].get<int>(), 30);
    EXPECT_EQ(eps[k]["max_actions"], get(*c, eps[k]["execution_url"].get<std::string>()).body["max_actions"]);
  }
  EXPECT_EQ(eps[1]["label"], "success");
  // Paged.
  auto page = get(*c, "/v1/verbs/go/episodes?page_size=2");
  ASSERT_EQ(page.body["episodes"].size(), 2u);
  auto rest = get(*c, "/v1/verbs/go/episodes?page_size=2&page_token=" + page.body["next_page_token"].get<std::string>());
  ASSERT_EQ(rest.body["episodes"].size(), 1u);
  EXPECT_EQ(rest.body["episodes"][0]["id"], eps[2]["id"]);
  // Episodes are executions too; plain executions are not episodes.
  auto plain = post(*c, "/v1/verbs/go/executions", {{"scenario", set_}, {"iterations", 50}});
  ASSERT_EQ(plain.status, 202);
  EXPECT_EQ(plain.body["episode"], false);
  EXPECT_FALSE(plain.body.contains("demonstration"));
  wait_until_finished(*c, plain.headers.find("Location")->second);
  EXPECT_EQ(get(*c, "/v1/verbs/go/episodes").body["episodes"].size(), 3u);
  // A deleted robot demonstration stays listed as deleted, not stored again.
  ASSERT_EQ(del(*c, waiting("/v1/demonstrations/" + std::to_string(demo_id))).status, 204);
  const json listed = get(*c, "/v1/verbs/go/episodes").body["episodes"][0]["demonstration"];
  EXPECT_EQ(listed["deleted"], true) << listed.dump();
  EXPECT_EQ(listed["id"], demo_id);
}

TEST_F(EpisodesTest, BadTeachingRequestsNameTheField) {
  auto c = daemon_->client();
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "wave"}, {"roles", {"agent"}}}).status, 201);
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "go_via"}, {"roles", {"agent", "waypoint", "place"}}}).status, 201);
  expect_problem(post(*c, "/v1/verbs/nope/episodes", {{"scenario", set_}}), 404);
  expect_problem(get(*c, "/v1/verbs/nope/episodes"), 404);
  expect_problem(post(*c, "/v1/verbs/go_via/episodes", {{"scenario", set_}, {"index", 9}}), 422, "index");
  expect_problem(post(*c, "/v1/verbs/go_via/episodes", {{"scenario", set_}, {"planner", "x"}}), 422, "planner");
  expect_problem(get(*c, "/v1/verbs/go_via/episodes?page_size=0"), 422, "page_size");

  auto wave = post(*c, waiting("/v1/verbs/wave/demonstrations"),
                   {{"binding", {{"agent", "person"}}}, {"trace", {{"states", json::array({json::array({"Near(person,x)"})})}}}});
  ASSERT_EQ(wave.status, 201);
  const std::string wave_label = "/v1/demonstrations/" + std::to_string(wave.body["id"].get<std::int64_t>()) + "/label";
  auto no_validator = to_answer(c->Put(wave_label + "?auto=true", "", "application/json"));
  expect_problem(no_validator, 422, "auto");
  EXPECT_NE(no_validator.body["detail"].get<std::string>().find("no validator"), std::string::npos);
  expect_problem(to_answer(c->Put(wave_label + "?auto=maybe", "", "application/json")), 422, "auto");
  {  // `curl -X PUT` sends no Content-Length: no body, answered at once (not after a read timeout).
    RawConnection raw(daemon_->port());
    ASSERT_TRUE(raw.send_all("PUT " + wave_label + "?auto=true HTTP/1.1\r\nHost: localhost\r\n\r\n"));
    const auto t0 = std::chrono::steady_clock::now();
    const std::string answer = raw.read_response();
    EXPECT_EQ(status_of(answer), 422) << answer;
    EXPECT_EQ(body_of(answer).value("field", std::string()), "auto") << answer;
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(3));
  }
  expect_problem(put(*c, wave_label + "?auto=true", {{"label", "success"}}), 422, "label");
  expect_problem(to_answer(c->Put("/v1/demonstrations/999999/label?auto=true", "", "application/json")), 404);

  // A go_via trace whose binding lacks the waypoint cannot be judged.
  auto partial = post(*c, waiting("/v1/verbs/go_via/demonstrations"),
                      {{"binding", {{"agent", "person"}, {"place", "place"}}},
                       {"trace", {{"states", json::array({json::array({"Collision(person,place)"})})}}}});
  ASSERT_EQ(partial.status, 201);
  expect_problem(to_answer(c->Put("/v1/demonstrations/" + std::to_string(partial.body["id"].get<std::int64_t>()) +
                                      "/label?auto=true", "", "application/json")),
                 422, "binding");
  // auto=false is the plain relabel.
  auto plain = put(*c, wave_label + "?auto=false", {{"label", "neither"}});
  EXPECT_EQ(plain.status, 200);
  EXPECT_EQ(plain.body["label"], "neither");
}

// clients/curl/teach.sh runs a whole learning trajectory against a server,
// with curl and jq only, the teacher's demonstrations from `verbd simulate`.
TEST(TeachScript, RunsALearningTrajectoryOverHttp) {
  const std::string dir = temp_dir("teach-script");
  Daemon d(dir + "/verbd.db", {"--workers", "1"});
  ASSERT_TRUE(d.start());
  const std::string file = dir + "/go.yaml";
  ASSERT_EQ(run_verbd("scenarios generate --verb go --count 3 --seed 3 --out " + file, true).status, 0);
  const std::string cmd = "VERBD_BIN=" + std::string(VERBD_BINARY) + " ITERATIONS=200 SEED=2 bash " +
                          std::string(VERBD_SOURCE_DIR) + "/clients/curl/teach.sh go " + file +
                          " http://127.0.0.1:" + std::to_string(d.port()) + " 2>&1";
  const CommandResult taught = run_shell(cmd);
  ASSERT_EQ(taught.status, 0) << taught.out;
  EXPECT_NE(taught.out.find("scenario set 1: 3 scenarios"), std::string::npos) << taught.out;
  EXPECT_NE(taught.out.find("episodes: 3,"), std::string::npos) << taught.out;
  auto c = d.client();
  const json eps = get(*c, "/v1/verbs/go/episodes").body["episodes"];
  ASSERT_EQ(eps.size(), 3u) << eps.dump();
  std::set<int> scenarios;
  for (const auto& e : eps) {
    EXPECT_EQ(e["status"], "succeeded");
    EXPECT_EQ(e["demonstration"]["label"], e["label"]) << "labelled by the validator";
    scenarios.insert(e["index"].get<int>());
  }
  EXPECT_EQ(scenarios.size(), 3u) << "every scenario once";
  // Each episode added the robot's trace and the teacher's demonstration.
  EXPECT_EQ(get(*c, "/v1/verbs/go").body["demonstrations"], 6);
  auto demos = get(*c, "/v1/verbs/go/demonstrations").body["demonstrations"];
  int teacher = 0;
  for (const auto& demo : demos) {
    if (demo["source"] != "teacher") continue;
    ++teacher;
    EXPECT_EQ(demo["label"], "success");
    EXPECT_EQ(demo["scenario"].get<std::string>().rfind("scenarios/1#", 0), 0u) << demo.dump();
  }
  EXPECT_EQ(teacher, 3);
  // Bad use: a verb without a validator, a missing file.
  const std::string bad = "bash " + std::string(VERBD_SOURCE_DIR) + "/clients/curl/teach.sh wave " + file + " 2>&1";
  const CommandResult refused = run_shell(bad);
  EXPECT_NE(refused.status, 0);
  EXPECT_NE(refused.out.find("not a WW2D verb"), std::string::npos) << refused.out;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace verbd::testing
