// Work limits and the memory budget against the real daemon (issue #17,
// finding 2): each request of the issue whose work grows faster than its
// body is refused from an estimate of its parsed input, quickly, without the
// daemon's memory growing, with a problem that names the limit's flag; and
// the memory budget turns away a request that would hold more than it.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

#include "shared_daemon.h"

namespace verbd::testing {
namespace {

using Clock = std::chrono::steady_clock;

// The daemon's resident set in MiB (VmRSS of /proc/<pid>/status).
long rss_mib(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6)) / 1024;
  }
  return -1;
}

// A 422 too-much-work problem naming `flag`, answered within 5 s.
void expect_too_much_work(const Answer& a, const std::string& flag, Clock::time_point sent) {
  expect_problem(a, 422);
  EXPECT_EQ(a.body.value("type", std::string()), "urn:verbd:problem:too-much-work") << a.body.dump();
  EXPECT_NE(a.body.value("detail", std::string()).find("--" + flag), std::string::npos) << a.body.dump();
  EXPECT_LT(Clock::now() - sent, std::chrono::seconds(5));
}

// n objects "o0".."o<n-1>", each in one proposition with the place.
json many_objects_state(int n) {
  json state = json::array();
  for (int i = 0; i < n; ++i) state.push_back("InFrontOf(o" + std::to_string(i) + ",home)");
  return state;
}

// 1 000 fluents spanning [0, 10^6): 10^9 cells as one state per step.
json long_fluents() {
  json fl = json::array();
  for (int i = 0; i < 1000; ++i) fl.push_back({{"p", "P" + std::to_string(i) + "(a,b)"}, {"start", 0}, {"end", 1'000'000}});
  return {{"fluents", fl}};
}

class LimitsTest : public SharedDaemonTest<LimitsTest> {
 protected:
  static void SetUpTestSuite() {
    ASSERT_TRUE(start_daemon("limits"));
    auto c = daemon_->client();
    ASSERT_TRUE(teach_go(*c));
  }
  // Runs `send`, then checks the daemon grew by less than 200 MiB.
  template <typename F>
  void within_memory(F send) {
    const long before = rss_mib(daemon_->pid());
    send();
    const long after = rss_mib(daemon_->pid());
    EXPECT_LT(after - before, 200) << "RSS " << before << " -> " << after << " MiB";
  }
};

TEST_F(LimitsTest, OneStateOfTwentyThousandPropositionsIsRefusedBeforeItsAllenPairs) {
  within_memory([&] {
    json state = json::array();
    for (int i = 0; i < 20000; ++i) state.push_back("P" + std::to_string(i) + "(a,b)");
    auto c = daemon_->client();
    const auto sent = Clock::now();
    auto a = post(*c, "/v1/classify", {{"trace", {{"states", json::array({state})}}}});
    expect_too_much_work(a, "max-allen-pairs", sent);
    EXPECT_EQ(a.body.value("field", std::string()), "trace");
  });
}

TEST_F(LimitsTest, LongFluentsAreRefusedInDemonstrationsClassifyAndRecognize) {
  within_memory([&] {
    auto c = daemon_->client();
    auto sent = Clock::now();
    expect_too_much_work(post(*c, "/v1/verbs/go/demonstrations",
                              {{"label", "success"}, {"binding", {{"agent", "a"}, {"place", "b"}}}, {"trace", long_fluents()}}),
                         "max-trace-cells", sent);
    sent = Clock::now();
    expect_too_much_work(post(*c, "/v1/classify", {{"trace", long_fluents()}}), "max-trace-cells", sent);
    sent = Clock::now();
    expect_too_much_work(post(*c, "/v1/recognize", {{"trace", long_fluents()}}), "max-trace-cells", sent);
    // The same as a Kerr Lisp file.
    std::string lisp = "(1\n (\n";
    for (int i = 0; i < 1000; ++i) lisp += "  (\"P" + std::to_string(i) + "(a,b)\" 0 1000000)\n";
    lisp += " ))\n";
    sent = Clock::now();
    auto a = post_raw(*c, "/v1/verbs/go:import?binding=agent:a,place:b", lisp, "text/plain");
    expect_too_much_work(a, "max-trace-cells", sent);
  });
  // Nothing was stored: the verb's demonstrations are the three of the setup.
  auto c = daemon_->client();
  auto list = get(*c, "/v1/verbs/go/demonstrations");
  ASSERT_EQ(list.status, 200);
  EXPECT_EQ(list.body["demonstrations"].size(), 3u);
}

TEST_F(LimitsTest, BindingSearchTimesStepsIsRefused) {
  within_memory([&] {
    // 70 objects: 4 830 (agent, place) bindings, each over 10^6 steps.
    json fl = json::array();
    for (int i = 0; i < 69; ++i) fl.push_back({{"p", "InFrontOf(o" + std::to_string(i) + ",x)"}, {"start", 0}, {"end", 1}});
    auto c = daemon_->client();
    const auto sent = Clock::now();
    auto a = post(*c, "/v1/recognize", {{"trace", {{"fluents", fl}, {"length", 1'000'000}}}});
    expect_too_much_work(a, "max-recognition-work", sent);
  });
}

TEST_F(LimitsTest, AStreamWithSeventyObjectsIsRefusedAndLeftAsItWas) {
  within_memory([&] {
    auto c = daemon_->client();
    auto s = post(*c, "/v1/streams", json::object());
    ASSERT_EQ(s.status, 201) << s.body.dump();
    const std::string id = s.body["id"];
    auto a = post(*c, "/v1/streams/" + id + "/states", {{"states", json::array({many_objects_state(69)})}});
    expect_problem(a, 422, "binding");
    EXPECT_NE(a.body.value("detail", std::string()).find("--max-stream-recognizers"), std::string::npos) << a.body.dump();
    auto d = get(*c, "/v1/streams/" + id);
    ASSERT_EQ(d.status, 200);
    EXPECT_EQ(d.body["recognizers"], 0);
    EXPECT_EQ(del(*c, "/v1/streams/" + id).status, 204);
  });
}

TEST_F(LimitsTest, ExecutionIterationsTimesThreadsIsRefused) {
  auto c = daemon_->client();
  const auto sent = Clock::now();
  auto a = post(*c, "/v1/verbs/go/executions", {{"scenario", 1}, {"iterations", 10'000'000}, {"threads", 64}});
  expect_too_much_work(a, "max-planning-iterations", sent);
  EXPECT_EQ(a.body.value("field", std::string()), "threads");
  auto e = post(*c, "/v1/verbs/go/episodes", {{"scenario", 1}, {"iterations", 10'000'000}});
  expect_too_much_work(e, "max-planning-iterations", sent);
}

TEST_F(LimitsTest, AFourMegabyteYamlFlowSequenceIsRefusedBeforeItIsBuilt) {
  within_memory([&] {
    std::string yaml = "start: [";
    while (yaml.size() < (std::size_t{4} << 20)) yaml += "0,";
    yaml += "0]\n";
    auto c = daemon_->client();
    const auto sent = Clock::now();
    auto a = post_raw(*c, "/v1/scenarios", yaml, "application/yaml");
    expect_too_much_work(a, "max-scenario-nodes", sent);
    std::string deep(100, '[');
    auto d = post_raw(*c, "/v1/scenarios", "start: " + deep + "\n", "application/yaml");
    expect_problem(d, 400);
  });
}

TEST_F(LimitsTest, TheTeacherScenarioFilesFitTheDefaults) {
  const std::filesystem::path data = VERBD_SHARED_DATA;
  if (!std::filesystem::exists(data / "teacher")) GTEST_SKIP() << "no shared data at " << data;
  auto c = daemon_->client();
  for (const auto& f : std::filesystem::directory_iterator(data / "teacher" / "ww2d")) {
    std::ifstream in(f.path());
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    auto a = post_raw(*c, "/v1/scenarios?verb=" + f.path().stem().string(), text, "application/yaml");
    EXPECT_EQ(a.status, 201) << f.path() << ": " << a.body.dump();
  }
}

// A daemon with a 1 MiB memory budget.
class MemoryBudgetTest : public SharedDaemonTest<MemoryBudgetTest> {
 protected:
  static void SetUpTestSuite() { ASSERT_TRUE(start_daemon("memory-budget", {"--memory-budget", "1048576"})); }
};

TEST_F(MemoryBudgetTest, ARequestThatAloneWouldHoldMoreThanTheBudgetIs413) {
  auto c = daemon_->client();
  // 100 KB of JSON: reserves 40 x 100 KB = 4 MB, more than the 1 MiB budget.
  json fl = json::array();
  while (fl.dump().size() < 100'000) fl.push_back({{"p", "Near(a,b)"}, {"start", 0}, {"end", 1}});
  auto a = post(*c, "/v1/classify", {{"trace", {{"fluents", fl}}}});
  expect_problem(a, 413);
  EXPECT_EQ(a.body.value("type", std::string()), "urn:verbd:problem:memory-budget");
  EXPECT_NE(a.body.value("detail", std::string()).find("--memory-budget"), std::string::npos) << a.body.dump();
  // A small request fits, and the refused one gave nothing to keep.
  auto small = post(*c, "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}});
  EXPECT_EQ(small.status, 201) << small.body.dump();
}

}  // namespace
}  // namespace verbd::testing

namespace verbd::testing {
namespace {

// A daemon whose open streams may hold 2 recognizers in all.
class TotalRecognizersTest : public SharedDaemonTest<TotalRecognizersTest> {
 protected:
  static void SetUpTestSuite() {
    ASSERT_TRUE(start_daemon("total-recognizers", {"--max-total-recognizers", "2"}));
    auto c = daemon_->client();
    ASSERT_TRUE(teach_go(*c));
  }
};

TEST_F(TotalRecognizersTest, StreamsTogetherHoldAtMostTheTotalAndGiveItBackWhenClosed) {
  auto c = daemon_->client();
  const json two_places = {{"states", json::array({json::array({"InFrontOf(r2,home)", "InFrontOf(r2,park)"})})}};
  auto first = post(*c, "/v1/streams", {{"binding", {{"agent", "r2"}}}});
  ASSERT_EQ(first.status, 201) << first.body.dump();
  const std::string a = first.body["id"];
  auto fed = post(*c, "/v1/streams/" + a + "/states", two_places);
  ASSERT_EQ(fed.status, 200) << fed.body.dump();
  EXPECT_EQ(fed.body["recognizers"], 2);

  auto second = post(*c, "/v1/streams", {{"binding", {{"agent", "r2"}}}});
  ASSERT_EQ(second.status, 201) << second.body.dump();
  const std::string b = second.body["id"];
  auto refused = post(*c, "/v1/streams/" + b + "/states", two_places);
  expect_problem(refused, 503);
  EXPECT_NE(refused.body.value("detail", std::string()).find("--max-total-recognizers"), std::string::npos)
      << refused.body.dump();

  EXPECT_EQ(del(*c, "/v1/streams/" + a).status, 204);
  auto now = post(*c, "/v1/streams/" + b + "/states", two_places);
  EXPECT_EQ(now.status, 200) << now.body.dump();
  EXPECT_EQ(now.body["recognizers"], 2);
}

}  // namespace
}  // namespace verbd::testing
