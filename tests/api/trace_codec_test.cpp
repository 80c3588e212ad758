// The "tracks" trace format: raw object states per step become the WW2D
// relational states (core/sim/relations.h) and then fluents; every bad input
// is a 422 naming the field under trace.tracks.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include <nlohmann/json.hpp>

#include "api/trace_codec.h"

namespace verbd::api {
namespace {

using nlohmann::json;

// The agent r2 faces +x and drives towards the place `dock` at x = 5:
// steps 0–4 ahead of it and closing in, 5 touching it (0.5 m apart, under
// 0.25 + 0.5 m), 6 resting there.
json approach() {
  json frames = json::array();
  for (double x : {0.0, 1.0, 2.0, 3.0, 4.0, 4.5, 4.5}) {
    frames.push_back({{{"x", x}, {"y", 0.0}, {"heading", 0.0}, {"vx", 1.0}}, {{"x", 5.0}, {"y", 0.0}}});
  }
  return {{"tracks",
           {{"objects", {{{"name", "r2"}, {"className", "agent"}}, {{"name", "dock"}, {"className", "obstacle"}}}},
            {"frames", frames}}}};
}

const NamedFluent* find(const RelationalTrace& t, const std::string& prop) {
  for (const auto& f : t.fluents) {
    if (f.prop == prop) return &f;
  }
  return nullptr;
}

TEST(TracksFormat, AnAgentApproachingAPlaceGivesItsRelationalStates) {
  TraceCodecs codecs;
  auto d = codecs.decode(approach(), "trace");
  ASSERT_TRUE(d.ok()) << d.problem.field << ": " << d.problem.detail;
  EXPECT_EQ(d.value->format, "tracks");
  const auto& r = d.value->relational;
  // Collapsed states: {InFrontOf} · {InFrontOf, DistanceDecreased×2} (steps
  // 1–4) · {Collision×2, DistanceDecreased×2} · {Collision×2, DistanceConstant×2}.
  EXPECT_EQ(r.length, 4);
  const std::vector<NamedFluent> expected{
      {"InFrontOf(r2,dock)", 0, 2},         {"DistanceDecreased(r2,dock)", 1, 3},
      {"DistanceDecreased(dock,r2)", 1, 3}, {"Collision(r2,dock)", 2, 4},
      {"Collision(dock,r2)", 2, 4},         {"DistanceConstant(r2,dock)", 3, 4},
      {"DistanceConstant(dock,r2)", 3, 4}};
  for (const auto& e : expected) {
    const auto* f = find(r, e.prop);
    ASSERT_NE(f, nullptr) << e.prop;
    EXPECT_EQ(*f, e);
  }
  EXPECT_EQ(r.fluents.size(), expected.size());
  // Obstacles have no bearing relations; the agent never saw the dock behind it.
  EXPECT_EQ(find(r, "Behind(r2,dock)"), nullptr);
  EXPECT_EQ(find(r, "InFrontOf(dock,r2)"), nullptr);
}

TEST(TracksFormat, HeadingAndDefaultsFollowTheExtractor) {
  // Facing away (heading π) the dock is behind; heading, velocities and the
  // radius default (agent 0.25 m, obstacle 0.5 m).
  json t = approach();
  for (auto& f : t["tracks"]["frames"]) f[0]["heading"] = M_PI;
  auto d = TraceCodecs().decode(t, "trace");
  ASSERT_TRUE(d.ok()) << d.problem.detail;
  ASSERT_NE(find(d.value->relational, "Behind(r2,dock)"), nullptr);
  EXPECT_EQ(find(d.value->relational, "InFrontOf(r2,dock)"), nullptr);
  // A radius of 10 m touches from the first step, and a touching agent has
  // no bearing relation.
  json big = approach();
  big["tracks"]["objects"][1]["radius"] = 10.0;
  auto b = TraceCodecs().decode(big, "trace");
  ASSERT_TRUE(b.ok()) << b.problem.detail;
  ASSERT_NE(find(b.value->relational, "Collision(r2,dock)"), nullptr);
  EXPECT_EQ(find(b.value->relational, "Collision(r2,dock)")->start, 0);
  EXPECT_EQ(find(b.value->relational, "InFrontOf(r2,dock)"), nullptr);
}

// The problem of decoding `t`, which must fail.
Problem problem_of(const json& t, const TraceLimits& limits = {}) {
  TraceCodecs codecs;
  codecs.set_limits(limits);
  auto d = codecs.decode(t, "trace");
  EXPECT_FALSE(d.ok());
  EXPECT_EQ(d.problem.status, 422);
  return d.problem;
}

TEST(TracksFormat, BadInputIsRefusedNamingTheField) {
  {  // missing x
    json t = approach();
    t["tracks"]["frames"][1][0].erase("x");
    EXPECT_EQ(problem_of(t).field, "trace.tracks.frames[1][0].x");
  }
  {  // NaN (a JSON value built in code; a parsed body cannot carry one)
    json t = approach();
    t["tracks"]["frames"][3][1]["x"] = std::nan("");
    const Problem p = problem_of(t);
    EXPECT_EQ(p.field, "trace.tracks.frames[3][1].x");
    EXPECT_NE(p.detail.find("finite"), std::string::npos);
  }
  {  // a string where a number belongs
    json t = approach();
    t["tracks"]["frames"][2][0]["vy"] = "fast";
    EXPECT_EQ(problem_of(t).field, "trace.tracks.frames[2][0].vy");
  }
  {  // wrong frame width
    json t = approach();
    t["tracks"]["frames"][2].erase(1);
    const Problem p = problem_of(t);
    EXPECT_EQ(p.field, "trace.tracks.frames[2]");
    EXPECT_NE(p.detail.find("expected 2"), std::string::npos);
  }
  {  // a misspelt member is not silently ignored
    json t = approach();
    t["tracks"]["frames"][0][0]["heding"] = 1.0;
    EXPECT_EQ(problem_of(t).field, "trace.tracks.frames[0][0].heding");
    json u = approach();
    u["tracks"]["objects"][0]["class"] = "agent";
    EXPECT_EQ(problem_of(u).field, "trace.tracks.objects[0].class");
    json v = approach();
    v["tracks"]["frame"] = json::array();
    EXPECT_EQ(problem_of(v).field, "trace.tracks.frame");
  }
  {  // too many objects
    json t = approach();
    json objects = json::array(), frame = json::array();
    for (int i = 0; i < 65; ++i) {
      objects.push_back({{"name", "o" + std::to_string(i)}, {"className", "obstacle"}});
      frame.push_back({{"x", i}, {"y", 0}});
    }
    t["tracks"] = {{"objects", objects}, {"frames", {frame}}};
    const Problem p = problem_of(t);
    EXPECT_EQ(p.field, "trace.tracks.objects");
    EXPECT_NE(p.detail.find("64"), std::string::npos);
  }
  {  // objects: unknown class, duplicate or unusable names
    json t = approach();
    t["tracks"]["objects"][1]["className"] = "wall";
    EXPECT_EQ(problem_of(t).field, "trace.tracks.objects[1].className");
    json d = approach();
    d["tracks"]["objects"][1]["name"] = "r2";
    EXPECT_EQ(problem_of(d).field, "trace.tracks.objects[1].name");
    json c = approach();
    c["tracks"]["objects"][0]["name"] = "r2,dock";
    EXPECT_EQ(problem_of(c).field, "trace.tracks.objects[0].name");
    json l = approach();
    l["tracks"]["objects"][1]["name"] = std::string(1010, 'd');  // DistanceDecreased(r2,ddd…) > 1024 bytes
    EXPECT_EQ(problem_of(l).field, "trace.tracks.objects[1].name");
    json r = approach();
    r["tracks"]["objects"][0]["radius"] = -1;
    EXPECT_EQ(problem_of(r).field, "trace.tracks.objects[0].radius");
    json none = approach();
    none["tracks"]["objects"] = json::array();
    EXPECT_EQ(problem_of(none).field, "trace.tracks.objects");
  }
  {  // the shape of the tracks themselves
    EXPECT_EQ(problem_of({{"tracks", json::array()}}).field, "trace.tracks");
    json t = approach();
    t["tracks"].erase("frames");
    EXPECT_EQ(problem_of(t).field, "trace.tracks.frames");
    t["tracks"]["frames"] = json::array();
    EXPECT_EQ(problem_of(t).field, "trace.tracks.frames");
    json o = approach();
    o["tracks"].erase("objects");
    EXPECT_EQ(problem_of(o).field, "trace.tracks.objects");
  }
  {  // the trace limits apply: steps, and the proposition size
    TraceLimits few;
    few.max_steps = 6;
    const Problem p = problem_of(approach(), few);
    EXPECT_EQ(p.field, "trace.tracks.frames");
    EXPECT_NE(p.detail.find("at most 6"), std::string::npos);
    TraceLimits short_props;
    short_props.max_proposition_bytes = 24;  // DistanceDecreased(r2,dock) has 26
    EXPECT_EQ(problem_of(approach(), short_props).field, "trace.tracks.objects[1].name");
  }
}

TEST(TracksFormat, TheExtractionWorkIsBounded) {
  // 64 objects × 63 × 2 500 frames is over 10 million (pair, frame)
  // combinations: refused before any parsing.
  json objects = json::array();
  for (int i = 0; i < 64; ++i) objects.push_back({{"name", "o" + std::to_string(i)}, {"className", "obstacle"}});
  json frames = json::array();
  for (int f = 0; f < 2500; ++f) frames.push_back(json::array());
  const Problem p = problem_of({{"tracks", {{"objects", objects}, {"frames", frames}}}});
  EXPECT_EQ(p.field, "trace.tracks.frames");
  EXPECT_NE(p.detail.find("fewer objects"), std::string::npos);
}

TEST(TracksFormat, ConcurrentDecodesAgree) {
  // One TraceCodecs shared by threads (as in the daemon): each decode has
  // its own symbol table, so the results are the same as alone.
  const TraceCodecs codecs;
  const auto alone = codecs.decode(approach(), "trace");
  ASSERT_TRUE(alone.ok());
  std::vector<std::thread> threads;
  std::vector<int> same(4, 0);
  for (int k = 0; k < 4; ++k) {
    threads.emplace_back([&, k] {
      for (int i = 0; i < 50; ++i) {
        auto d = codecs.decode(approach(), "trace");
        same[static_cast<std::size_t>(k)] += d.ok() && d.value->relational == alone.value->relational;
      }
    });
  }
  for (auto& t : threads) t.join();
  for (int s : same) EXPECT_EQ(s, 50);
}

// ---------------------------------------------------------------- the registry

TEST(TraceCodecs, StatesAreCollapsedIntoFluents) {
  TraceCodecs codecs;
  auto d = codecs.decode({{"states", {{"A"}, {"A"}, {"A", "B"}, nlohmann::json::array()}}}, "trace");
  ASSERT_TRUE(d.ok()) << d.problem.detail;
  EXPECT_EQ(d.value->format, "states");
  EXPECT_EQ(d.value->relational.length, 3);
  ASSERT_EQ(d.value->relational.fluents.size(), 2u);
  EXPECT_EQ(d.value->relational.fluents[0], (NamedFluent{"A", 0, 2}));
  EXPECT_EQ(d.value->relational.fluents[1], (NamedFluent{"B", 1, 2}));
}

TEST(TraceCodecs, FluentsKeepTheirLength) {
  TraceCodecs codecs;
  auto d = codecs.decode({{"fluents", {{{"p", "A(x)"}, {"start", 1}, {"end", 4}}}}, {"length", 9}}, "trace");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d.value->relational.length, 9);
  auto no_len = codecs.decode({{"fluents", {{{"p", "A(x)"}, {"start", 1}, {"end", 4}}}}}, "trace");
  EXPECT_EQ(no_len.value->relational.length, 4);
}

// A format added from outside, as "tracks" was added.
class ConstantFormat final : public TraceFormat {
 public:
  std::string key() const override { return "constant"; }
  Decoded<RelationalTrace> decode(const nlohmann::json&, const std::string&, const TraceLimits&) const override {
    return {RelationalTrace{{{"Const()", 0, 1}}, 1}, {}};
  }
};

TEST(TraceCodecs, AnotherFormatCanBeRegistered) {
  TraceCodecs codecs;
  codecs.add(std::make_unique<ConstantFormat>());
  auto d = codecs.decode({{"constant", true}}, "trace");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d.value->format, "constant");
  auto none = codecs.decode({{"frames", 1}}, "trace");
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.problem.detail.find("states, fluents, tracks, constant"), std::string::npos);
}

TEST(TraceCodecs, ErrorsNameTheField) {
  TraceCodecs codecs;
  auto e = codecs.decode({{"fluents", {{{"p", "A"}, {"start", 3}, {"end", 1}}}}}, "trace");
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.problem.status, 422);
  EXPECT_EQ(e.problem.field, "trace.fluents[0].end");
  auto s = codecs.decode({{"states", {{"ok"}, {std::string(2000, 'x')}}}}, "q");
  EXPECT_EQ(s.problem.field, "q.states[1][0]");
  auto c = codecs.decode({{"states", {{"bad\nline"}}}}, "trace");
  EXPECT_EQ(c.problem.field, "trace.states[0][0]");
}

}  // namespace
}  // namespace verbd::api
