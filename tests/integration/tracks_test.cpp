// Raw object tracks over HTTP against the real daemon: demonstrations
// uploaded as {"trace": {"tracks": …}} (JSON and NDJSON) are stored as
// uploaded with trace_format "tracks" and learned from like any other
// trace; /v1/classify and /v1/recognize take tracks too; bad tracks are 422
// problems naming the field.
#include <gtest/gtest.h>

#include <algorithm>

#include "shared_daemon.h"

namespace verbd::testing {
namespace {

json objects(const std::string& agent, const std::string& place) {
  return json::array({{{"name", agent}, {"className", "agent"}}, {{"name", place}, {"className", "obstacle"}}});
}

// The agent, facing +x, drives from x = start towards the place at x = 5
// and stops on it (the go verb); with `away` it starts on the place and
// drives off backwards (a different verb).
json frames(double start, bool away = false) {
  json f = json::array();
  std::vector<double> xs;
  for (double x = start; x < 4.5; x += 1.0) xs.push_back(x);
  xs.push_back(4.6);
  xs.push_back(4.6);
  if (away) std::reverse(xs.begin(), xs.end());
  for (double x : xs) f.push_back({{{"x", x}, {"y", 1.0}, {"heading", 0.0}}, {{"x", 5.0}, {"y", 1.0}}});
  return f;
}

json tracks(const std::string& agent, const std::string& place, double start, bool away = false) {
  return {{"tracks", {{"objects", objects(agent, place)}, {"frames", frames(start, away)}}}};
}

class TracksTest : public SharedDaemonTest<TracksTest> {
 protected:
  static void SetUpTestSuite() {
    ASSERT_TRUE(start_daemon("tracks"));
    auto c = daemon_->client();
    for (const char* verb : {"go", "leave"}) {
      ASSERT_EQ(post(*c, "/v1/verbs", {{"name", verb}, {"roles", {"agent", "place"}}}).status, 201);
    }
    for (double start : {0.0, 1.0, 2.0}) {
      for (bool away : {false, true}) {
        auto d = post(*c, waiting(std::string("/v1/verbs/") + (away ? "leave" : "go") + "/demonstrations"),
                      {{"label", "success"}, {"binding", {{"agent", "r2"}, {"place", "dock"}}},
                       {"trace", tracks("r2", "dock", start, away)}});
        ASSERT_EQ(d.status, 201) << d.body.dump();
      }
    }
  }
};

TEST_F(TracksTest, ATracksDemonstrationIsStoredAsUploaded) {
  auto c = daemon_->client();
  const json trace = tracks("r2", "dock", 0.5);
  auto d = post(*c, waiting("/v1/verbs/go/demonstrations"),
                {{"binding", {{"agent", "r2"}, {"place", "dock"}}}, {"trace", trace}});
  ASSERT_EQ(d.status, 201) << d.body.dump();
  EXPECT_EQ(d.body["trace_format"], "tracks");
  // InFrontOf · InFrontOf+DistanceDecreased · Collision+DistanceDecreased ·
  // Collision+DistanceConstant.
  EXPECT_EQ(d.body["steps"], 4);
  auto back = get(*c, "/v1/demonstrations/" + std::to_string(d.body["id"].get<int>()));
  ASSERT_EQ(back.status, 200) << back.body.dump();
  EXPECT_EQ(back.body["trace_format"], "tracks");
  EXPECT_EQ(back.body["trace"], trace);
}

TEST_F(TracksTest, StatesOnRequestGiveEachStepAndItsFirstFrame) {
  auto c = daemon_->client();
  auto d = post(*c, "/v1/verbs/go/demonstrations",
                {{"binding", {{"agent", "r2"}, {"place", "dock"}}}, {"trace", tracks("r2", "dock", 0.5)}});
  ASSERT_EQ(d.status, 201) << d.body.dump();
  const std::string path = "/v1/demonstrations/" + std::to_string(d.body["id"].get<int>());
  EXPECT_FALSE(get(*c, path).body.contains("states"));  // only on request
  auto back = get(*c, path + "?include=states");
  ASSERT_EQ(back.status, 200) << back.body.dump();
  // Frames x = 0.5, 1.5, 2.5, 3.5, 4.6, 4.6: the four collapsed steps of
  // ATracksDemonstrationIsStoredAsUploaded, the contact from frame 4 on.
  const json& states = back.body["states"];
  ASSERT_EQ(states.size(), 4u) << back.body.dump();
  EXPECT_EQ(states[0], json::array({"InFrontOf(r2,dock)"}));
  auto holds = [](const json& state, const std::string& p) {
    return std::find(state.begin(), state.end(), json(p)) != state.end();
  };
  EXPECT_FALSE(holds(states[1], "Collision(r2,dock)"));
  EXPECT_TRUE(holds(states[2], "Collision(r2,dock)") && holds(states[2], "DistanceDecreased(r2,dock)")) << states.dump();
  EXPECT_TRUE(holds(states[3], "Collision(r2,dock)") && holds(states[3], "DistanceConstant(r2,dock)")) << states.dump();
  EXPECT_EQ(back.body["step_frames"], json::array({0, 1, 4, 5}));
  EXPECT_EQ(back.body["trace"], tracks("r2", "dock", 0.5));  // the rest as without the option

  // A states trace has no frames; an unknown include is a 422 naming it.
  auto st = post(*c, "/v1/verbs/go/demonstrations",
                 {{"trace", {{"states", {{"A(r2)"}, {"A(r2)"}, {"A(r2)", "B(r2)"}}}}}});
  ASSERT_EQ(st.status, 201) << st.body.dump();
  auto sb = get(*c, "/v1/demonstrations/" + std::to_string(st.body["id"].get<int>()) + "?include=states");
  ASSERT_EQ(sb.status, 200) << sb.body.dump();
  EXPECT_EQ(sb.body["states"], (json{{"A(r2)"}, {"A(r2)", "B(r2)"}}));
  EXPECT_FALSE(sb.body.contains("step_frames"));
  // A fluents trace is stored step by step; its states are collapsed as
  // recognition counts them, so recognition's steps index them.
  auto fl = post(*c, "/v1/verbs/go/demonstrations",
                 {{"trace", {{"fluents", {{{"p", "A(r2)"}, {"start", 0}, {"end", 3}}, {{"p", "B(r2)"}, {"start", 2}, {"end", 5}}}},
                             {"length", 5}}}});
  ASSERT_EQ(fl.status, 201) << fl.body.dump();
  auto fb = get(*c, "/v1/demonstrations/" + std::to_string(fl.body["id"].get<int>()) + "?include=states");
  ASSERT_EQ(fb.status, 200) << fb.body.dump();
  EXPECT_EQ(fb.body["states"], (json{{"A(r2)"}, {"A(r2)", "B(r2)"}, {"B(r2)"}})) << fb.body.dump();
  expect_problem(get(*c, path + "?include=frames"), 422, "include");
}

TEST_F(TracksTest, StatesPastTheLargestBodyAreTooMuchWork) {
  auto c = daemon_->client();
  // One fluent over a million steps: a small upload whose states (31 bytes
  // a step) pass the default 16 MiB --max-body-bytes.
  auto d = post(*c, "/v1/verbs/go/demonstrations",
                {{"trace", {{"fluents", {{{"p", "LongPropositionName(r2,dock)"}, {"start", 0}, {"end", 1000000}}}},
                            {"length", 1000000}}}});
  ASSERT_EQ(d.status, 201) << d.body.dump();
  const std::string path = "/v1/demonstrations/" + std::to_string(d.body["id"].get<int>());
  auto r = get(*c, path + "?include=states");
  expect_problem(r, 422, "include");
  EXPECT_EQ(r.body["type"], "urn:verbd:problem:too-much-work") << r.body.dump();
  EXPECT_NE(r.body["detail"].get<std::string>().find("--max-body-bytes"), std::string::npos) << r.body.dump();
  EXPECT_EQ(get(*c, path).status, 200);  // without the states it is answered as before
}

TEST_F(TracksTest, NdjsonTracksCarryTheObjectsInTheHeader) {
  auto c = daemon_->client();
  std::string body = json{{"label", "success"}, {"binding", {{"agent", "r2"}, {"place", "dock"}}},
                          {"format", "tracks"}, {"objects", objects("r2", "dock")}}.dump() + "\n";
  for (const auto& f : frames(1.5)) body += f.dump() + "\n";
  auto d = post_raw(*c, waiting("/v1/verbs/go/demonstrations"), body, "application/x-ndjson");
  ASSERT_EQ(d.status, 201) << d.body.dump();
  EXPECT_EQ(d.body["trace_format"], "tracks");
  auto back = get(*c, "/v1/demonstrations/" + std::to_string(d.body["id"].get<int>()));
  ASSERT_EQ(back.status, 200);
  EXPECT_EQ(back.body["trace"], (json{{"tracks", {{"objects", objects("r2", "dock")}, {"frames", frames(1.5)}}}}));

  // Without the objects the frames mean nothing: 422 naming the header member.
  const std::string bare = json{{"format", "tracks"}}.dump() + "\n" + frames(1.5)[0].dump() + "\n";
  expect_problem(post_raw(*c, waiting("/v1/verbs/go/demonstrations"), bare, "application/x-ndjson"), 422, "objects");
  // A bad frame names its element of the trace.
  std::string bad = json{{"format", "tracks"}, {"objects", objects("r2", "dock")}}.dump() + "\n";
  bad += json::array({{{"x", 0}, {"y", 0}}, {{"y", 0}}}).dump() + "\n";
  expect_problem(post_raw(*c, waiting("/v1/verbs/go/demonstrations"), bad, "application/x-ndjson"), 422,
                 "trace.tracks.frames[0][1].x");
}

TEST_F(TracksTest, ClassifyAndRecognizeTakeTracks) {
  auto c = daemon_->client();
  // Other names than the demonstrations': the binding lifts them.
  auto r = post(*c, "/v1/classify",
                {{"trace", tracks("robot", "pad", 0.0)}, {"binding", {{"agent", "robot"}, {"place", "pad"}}}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  ASSERT_EQ(r.body["ranking"].size(), 2u);
  EXPECT_EQ(r.body["ranking"][0]["verb"], "go") << r.body.dump();
  auto away = post(*c, "/v1/classify",
                   {{"trace", tracks("robot", "pad", 0.0, true)}, {"binding", {{"agent", "robot"}, {"place", "pad"}}}});
  ASSERT_EQ(away.status, 200) << away.body.dump();
  EXPECT_EQ(away.body["ranking"][0]["verb"], "leave") << away.body.dump();

  // Recognition finds who did it without a binding. go is learned as the
  // touch, and a track's contact holds both ways, so both role assignments
  // recognize; (agent=pad, place=robot) has the robot's bearing of the pad
  // as InFrontOf(place,agent), which no demonstration held, so only the
  // assignment that fits is reported. A partial binding gives the same.
  auto g = post(*c, "/v1/recognize", {{"trace", tracks("robot", "pad", 0.0)}, {"verbs", {"go"}}});
  ASSERT_EQ(g.status, 200) << g.body.dump();
  ASSERT_EQ(g.body["occurrences"].size(), 1u) << g.body.dump();
  EXPECT_EQ(g.body["occurrences"][0]["verb"], "go");
  EXPECT_EQ(g.body["occurrences"][0]["binding"], (json{{"agent", "robot"}, {"place", "pad"}}));
  EXPECT_EQ(g.body["bindings_searched"], 2);
  EXPECT_EQ(g.body["steps"], 4);
  auto fixed = post(*c, "/v1/recognize",
                    {{"trace", tracks("robot", "pad", 0.0)}, {"verbs", {"go"}}, {"binding", {{"agent", "robot"}}}});
  ASSERT_EQ(fixed.status, 200) << fixed.body.dump();
  ASSERT_EQ(fixed.body["occurrences"].size(), 1u) << fixed.body.dump();
  EXPECT_EQ(fixed.body["occurrences"][0], g.body["occurrences"][0]);
}

TEST_F(TracksTest, BadTracksAreProblemsNamingTheField) {
  auto c = daemon_->client();
  auto demo = [&](const json& trace) { return post(*c, waiting("/v1/verbs/go/demonstrations"), {{"trace", trace}}); };
  json missing = tracks("r2", "dock", 0.0);
  missing["tracks"]["frames"][3][1].erase("x");
  expect_problem(demo(missing), 422, "trace.tracks.frames[3][1].x");
  json text = tracks("r2", "dock", 0.0);
  text["tracks"]["frames"][2][0]["heading"] = "east";
  expect_problem(demo(text), 422, "trace.tracks.frames[2][0].heading");
  json narrow = tracks("r2", "dock", 0.0);
  narrow["tracks"]["frames"][1] = json::array({{{"x", 0}, {"y", 0}}});
  expect_problem(demo(narrow), 422, "trace.tracks.frames[1]");
  json both = tracks("r2", "dock", 0.0);
  both["states"] = json::array({json::array()});
  expect_problem(demo(both), 422, "trace");
  expect_problem(post(*c, "/v1/classify", {{"trace", {{"tracks", {{"objects", objects("a", "b")}}}}}}), 422,
                 "trace.tracks.frames");
  expect_problem(post(*c, "/v1/recognize", {{"trace", {{"tracks", 3}}}}), 422, "trace.tracks");
}

}  // namespace
}  // namespace verbd::testing
