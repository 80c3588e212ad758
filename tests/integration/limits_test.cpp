// Work limits and the memory budget against the real daemon (issue #17,
// finding 2): each request of the issue whose work grows faster than its
// body is refused from an estimate of its parsed input, quickly, without the
// daemon's memory growing, with a problem that names the limit's flag; and
// the memory budget turns away a request that would hold more than it.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <atomic>
#include <iostream>
#include <mutex>
#include <thread>
#include <vector>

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
    expect_too_much_work(post(*c, waiting("/v1/verbs/go/demonstrations"),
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
    auto a = post_raw(*c, waiting("/v1/verbs/go:import?binding=agent:a,place:b"), lisp, "text/plain");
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

// n fluents of two propositions, each overlapping all the others: about
// n²/2 tokens of four kinds, so that a query of the same shape shares most of
// its tokens with a signature made of it.
json dense_fluents(int n) {
  json fl = json::array();
  for (int i = 0; i < n; ++i) fl.push_back({{"p", "P" + std::to_string(i % 2) + "(a)"}, {"start", i}, {"end", n + i}});
  return {{"fluents", fl}};
}

TEST_F(LimitsTest, AlignmentsOfFewKindsOfTokensAreBoundedInClassifyAndTraining) {
  auto c = daemon_->client();
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "dense"}, {"roles", {"agent"}}}).status, 201);
  const json demo = {{"label", "success"}, {"binding", {{"agent", "a"}}}, {"trace", dense_fluents(600)}};
  ASSERT_EQ(post(*c, waiting("/v1/verbs/dense/demonstrations"), demo).status, 201);
  // A small query of the verb is ranked. It also loads the classifier's
  // snapshot (the 179 700-token signature, which it keeps), so that what is
  // measured below is the refused query alone.
  auto small = post(*c, "/v1/classify", {{"trace", dense_fluents(10)}, {"binding", {{"agent", "a"}}}, {"verbs", {"dense"}}});
  EXPECT_EQ(small.status, 200) << small.body.dump();
  within_memory([&] {
    // 44 850 query tokens against 179 700 signature tokens: ~2.7e9 equal
    // pairs, an alignment of minutes. Refused from the estimate.
    const json query = {{"trace", dense_fluents(300)}, {"binding", {{"agent", "a"}}}, {"verbs", {"dense"}}};
    auto sent = Clock::now();
    auto a = post(*c, "/v1/classify", query);
    expect_too_much_work(a, "max-alignment-work", sent);
    EXPECT_EQ(a.body.value("field", std::string()), "trace");
  });
  // A second such success would align 179 700 x 179 700 / 2 pairs: it is
  // stored, the build ends, and the signature leaves it out.
  const auto sent = Clock::now();
  auto second = post(*c, waiting("/v1/verbs/dense/demonstrations"), demo);
  ASSERT_EQ(second.status, 201) << second.body.dump();
  EXPECT_EQ(second.body["training"].value("wait", std::string()), "included") << second.body.dump();
  EXPECT_LT(Clock::now() - sent, std::chrono::seconds(20));
  auto model = get(*c, "/v1/verbs/dense/model");
  ASSERT_EQ(model.status, 200);
  EXPECT_EQ(model.body["model"]["count"], 1) << "the second success was aligned";
  ASSERT_EQ(del(*c, "/v1/verbs/dense").status, 204);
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

// A daemon whose open streams' recognizers may hold 450 000 bytes and whose
// recognition work is at most 100 000, with a verb whose success is 2 000
// distinct states: its machine is a chain of 2 001 nodes, whose runs and
// proposals a recognizer may hold all of (about 98 KB), and 2 000 label
// propositions, so that every step encodes a state into 32 words. A count of recognizers
// alone let the streams hold (nodes x recognizers) of memory without bound.
class StreamMemoryTest : public SharedDaemonTest<StreamMemoryTest> {
 protected:
  static void SetUpTestSuite() {
    ASSERT_TRUE(start_daemon("stream-memory", {"--max-stream-memory", "450000", "--max-recognition-work", "100000"}));
    auto c = daemon_->client();
    ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "trek"}, {"roles", {"agent", "place"}}}).status, 201);
    json states = json::array();
    for (int i = 0; i < 2000; ++i) states.push_back(json::array({"Leg" + std::to_string(i) + "(r2,home)"}));
    auto d = post(*c, waiting("/v1/verbs/trek/demonstrations"),
                  {{"label", "success"}, {"binding", {{"agent", "r2"}, {"place", "home"}}}, {"trace", {{"states", states}}}});
    ASSERT_EQ(d.status, 201) << d.body.dump();
  }
  static json places(int n) {
    json state = json::array();
    for (int i = 0; i < n; ++i) state.push_back("InFrontOf(r2,p" + std::to_string(i) + ")");
    return {{"states", json::array({state})}};
  }
  // n steps alternating between two states of r2 and p0 (none collapses).
  static json alternating(int n) {
    json states = json::array();
    for (int i = 0; i < n; ++i) states.push_back(json::array({i % 2 ? "Ahead(r2,p0)" : "Behind(r2,p0)"}));
    return states;
  }
};

TEST_F(StreamMemoryTest, TheRecognizersOfAllStreamsHoldAtMostTheirBytes) {
  auto c = daemon_->client();
  auto open = [&] {
    auto s = post(*c, "/v1/streams", {{"verbs", {"trek"}}, {"binding", {{"agent", "r2"}}}});
    EXPECT_EQ(s.status, 201) << s.body.dump();
    return s.body.value("id", std::string());
  };
  const std::string a = open();
  auto fed = post(*c, "/v1/streams/" + a + "/states", places(3));
  ASSERT_EQ(fed.status, 200) << fed.body.dump();
  EXPECT_EQ(fed.body["recognizers"], 3);
  // Three more would pass what all streams may hold: retry later.
  const std::string b = open();
  auto refused = post(*c, "/v1/streams/" + b + "/states", places(3));
  expect_problem(refused, 503);
  EXPECT_NE(refused.body.value("detail", std::string()).find("--max-stream-memory"), std::string::npos)
      << refused.body.dump();
  // Six alone would: never, whatever closes.
  auto never = post(*c, "/v1/streams/" + b + "/states", places(6));
  expect_problem(never, 422, "binding");
  EXPECT_NE(never.body.value("detail", std::string()).find("--max-stream-memory"), std::string::npos)
      << never.body.dump();
  // Closing the first gives its bytes back.
  EXPECT_EQ(del(*c, "/v1/streams/" + a).status, 204);
  auto now = post(*c, "/v1/streams/" + b + "/states", places(3));
  EXPECT_EQ(now.status, 200) << now.body.dump();
  EXPECT_EQ(now.body["recognizers"], 3);
  EXPECT_EQ(now.body["steps"], 1);
}

// Every state costs each recognizer its encoding over the machines' label
// propositions, however few propositions it holds: a long batch over one
// recognizer is refused before any of it is applied.
TEST_F(StreamMemoryTest, ABatchPastTheRecognitionWorkIsRefusedBeforeAnyStateIsApplied) {
  auto c = daemon_->client();
  auto s = post(*c, "/v1/streams", {{"verbs", {"trek"}}, {"binding", {{"agent", "r2"}, {"place", "p0"}}}});
  ASSERT_EQ(s.status, 201) << s.body.dump();
  const std::string states = "/v1/streams/" + s.body.value("id", std::string()) + "/states";
  const auto sent = Clock::now();
  expect_too_much_work(post(*c, states, {{"states", alternating(10000)}}), "max-recognition-work", sent);
  auto fed = post(*c, states, {{"states", alternating(1000)}});
  ASSERT_EQ(fed.status, 200) << fed.body.dump();
  EXPECT_EQ(fed.body["steps"], 1000);
  EXPECT_EQ(fed.body["recognizers"], 1);
  EXPECT_EQ(del(*c, "/v1/streams/" + s.body.value("id", std::string())).status, 204);
}

// The same for POST /v1/recognize: 10 000 steps of one proposition are 20 000
// trace cells, far under the limit, but 10 000 encoded states of 32 words.
TEST_F(StreamMemoryTest, ARecognitionCountsEveryStepsEncoding) {
  auto c = daemon_->client();
  const json binding = {{"agent", "r2"}, {"place", "p0"}};
  const auto sent = Clock::now();
  expect_too_much_work(
      post(*c, "/v1/recognize", {{"verbs", {"trek"}}, {"binding", binding}, {"trace", {{"states", alternating(10000)}}}}),
      "max-recognition-work", sent);
  auto a = post(*c, "/v1/recognize", {{"verbs", {"trek"}}, {"binding", binding}, {"trace", {{"states", alternating(1000)}}}});
  EXPECT_EQ(a.status, 200) << a.body.dump();
}

// Eight streams hold kPlaces recognizers each, and the total allows one
// more. A long batch on one stream needs that one at its last state while
// other clients open streams that need it too. Whoever counts first gets
// it: the batch is either served whole or refused before any of its states
// is applied, every refused create is a clean 503, and the total is never
// passed. (A check at the start of the batch and a count at its end let a
// create take the recognizer in between: the batch then failed midway,
// 503 with its first states applied.) The creates start at a different
// delay each round so that some land while the batch runs.
class ConcurrentRecognizersTest : public SharedDaemonTest<ConcurrentRecognizersTest> {
 protected:
  static constexpr int kStreams = 8;
  static constexpr int kPlaces = 100;
  static constexpr std::size_t kTotal = kStreams * kPlaces + 1;
  static void SetUpTestSuite() {
    // Threads to spare: a refused create closes its connection, and the
    // transport counts it until its thread sees the close.
    ASSERT_TRUE(start_daemon("concurrent-recognizers",
                             {"--max-total-recognizers", std::to_string(kTotal), "--http-threads", "32"}));
    auto c = daemon_->client();
    ASSERT_TRUE(teach_go(*c));
  }
};

TEST_F(ConcurrentRecognizersTest, ABatchAndConcurrentStreamsCannotPassTheTotalAndARefusedBatchChangesNothing) {
  auto c = daemon_->client();
  const auto places = [](const std::string& agent) {
    json props = json::array();
    for (int p = 0; p < kPlaces; ++p) props.push_back("InFrontOf(" + agent + ",p" + std::to_string(p) + ")");
    return props;
  };
  // Every recognizer sees each state change: all places, then none, 400 times; then a new place.
  json batch = json::array();
  for (int k = 0; k < 400; ++k) batch.push_back(k % 2 ? places("r0") : json::array());
  batch.push_back(json::array({"InFrontOf(r0,park)"}));
  const json batch_body = {{"states", batch}};
  int batches_refused = 0;
  // One client per thread for every round. The batch takes seconds in a
  // sanitizer build (about 11 s a round there): the feeder's reads may wait
  // longer than the default 30 s.
  auto fc = daemon_->client();
  fc->set_read_timeout(120, 0);
  std::vector<std::unique_ptr<httplib::Client>> ocs;
  for (int t = 0; t < 2; ++t) ocs.push_back(daemon_->client());
  for (int round = 0; round < 12; ++round) {
    std::vector<std::string> ids(kStreams);
    for (int i = 0; i < kStreams; ++i) {
      const std::string agent = "r" + std::to_string(i);
      auto made = post(*c, "/v1/streams", {{"binding", {{"agent", agent}}}});
      ASSERT_EQ(made.status, 201) << made.body.dump();
      ids[i] = made.body["id"];
      auto first = post(*c, "/v1/streams/" + ids[i] + "/states", {{"states", json::array({places(agent)})}});
      ASSERT_EQ(first.status, 200) << first.body.dump();
      ASSERT_EQ(first.body["recognizers"], kPlaces);
    }
    std::atomic<bool> done{false};
    Answer fed;
    std::thread feeder([&] {
      fed = post(*fc, "/v1/streams/" + ids[0] + "/states", batch_body);
      done = true;
    });
    std::mutex mu;
    std::vector<std::string> opened;
    std::vector<std::thread> openers;
    for (int t = 0; t < 2; ++t) {
      openers.emplace_back([&, round, t] {
        std::this_thread::sleep_for(std::chrono::milliseconds(25 * round));
        auto& oc = ocs[t];
        do {
          auto a = post(*oc, "/v1/streams", {{"binding", {{"agent", "q"}, {"place", "home"}}}});
          std::lock_guard lock(mu);
          if (a.status == 201) {
            opened.push_back(a.body["id"]);
          } else {
            EXPECT_EQ(a.status, 503) << a.body.dump();
            EXPECT_NE(a.body.value("detail", std::string()).find("--max-total-recognizers"), std::string::npos)
                << a.body.dump();
          }
        } while (!done);
      });
    }
    feeder.join();
    for (auto& t : openers) t.join();

    auto now = get(*c, "/v1/streams/" + ids[0]);
    ASSERT_EQ(now.status, 200) << now.body.dump();
    if (fed.status == 200) {
      EXPECT_EQ(fed.body["recognizers"], kPlaces + 1) << fed.body.dump();
      EXPECT_EQ(now.body["steps"], 402) << now.body.dump();
    } else {
      ++batches_refused;
      expect_problem(fed, 503);
      EXPECT_NE(fed.body.value("detail", std::string()).find("--max-total-recognizers"), std::string::npos)
          << fed.body.dump();
      EXPECT_EQ(now.body["steps"], 1) << "round " << round << ": a refused batch moved its stream " << now.body.dump();
      EXPECT_EQ(now.body["recognizers"], kPlaces) << now.body.dump();
    }
    EXPECT_EQ((fed.status == 200 ? 1u : 0u) + opened.size(), 1u) << "round " << round << ": one recognizer was left";
    std::size_t held = 0;
    for (const auto& id : ids) held += get(*c, "/v1/streams/" + id).body.value("recognizers", std::size_t{0});
    for (const auto& id : opened) held += get(*c, "/v1/streams/" + id).body.value("recognizers", std::size_t{0});
    EXPECT_LE(held, kTotal) << "round " << round;
    for (const auto& id : ids) EXPECT_EQ(del(*c, "/v1/streams/" + id).status, 204);
    for (const auto& id : opened) EXPECT_EQ(del(*c, "/v1/streams/" + id).status, 204);
  }
  std::cout << "[ concurrent recognizers ] the batch was refused in " << batches_refused << " of 12 rounds\n";
}

// A long batch on one stream must not hold up the requests of the others:
// the registry's idle sweep used to wait for every stream's lock while it
// held the registry, so every stream request waited for that batch.
class StreamIsolationTest : public SharedDaemonTest<StreamIsolationTest> {
 protected:
  static void SetUpTestSuite() {
    ASSERT_TRUE(start_daemon("stream-isolation", {}));
    auto c = daemon_->client();
    ASSERT_TRUE(teach_go(*c));
  }
};

TEST_F(StreamIsolationTest, ALongBatchOnOneStreamDoesNotHoldUpAnotherStream) {
  auto c = daemon_->client();
  constexpr int kPlaces = 250;
  json all = json::array();
  for (int p = 0; p < kPlaces; ++p) all.push_back("InFrontOf(r0,p" + std::to_string(p) + ")");
  auto busy = post(*c, "/v1/streams", {{"binding", {{"agent", "r0"}}}});
  ASSERT_EQ(busy.status, 201) << busy.body.dump();
  const std::string busy_id = busy.body["id"];
  auto first = post(*c, "/v1/streams/" + busy_id + "/states", {{"states", json::array({all})}});
  ASSERT_EQ(first.status, 200) << first.body.dump();
  ASSERT_EQ(first.body["recognizers"], kPlaces);
  auto other = post(*c, "/v1/streams", {{"binding", {{"agent", "r1"}, {"place", "home"}}}});
  ASSERT_EQ(other.status, 201) << other.body.dump();
  const std::string other_id = other.body["id"];

  // Every recognizer sees every state change: all places, then none.
  const auto alternating = [&](int states) {
    json batch = json::array();
    for (int k = 0; k < states; ++k) batch.push_back(k % 2 ? all : json::array());
    return batch;
  };
  // A batch of about a second (600 states at most: about that in a release
  // build; a sanitizer build is tens of times slower), sized from a short
  // one, so that it stays long beside a read on any build and machine.
  constexpr int kProbe = 20;
  const auto probe_start = Clock::now();
  auto probe = post(*c, "/v1/streams/" + busy_id + "/states", {{"states", alternating(kProbe)}});
  ASSERT_EQ(probe.status, 200) << probe.body.dump();
  const double per_state = std::chrono::duration<double>(Clock::now() - probe_start).count() / kProbe;
  // At least 100 states, so that a probe slowed by the scheduler cannot
  // make the batches, and with them the bound below, tiny.
  const int states = 2 * std::clamp(static_cast<int>(0.5 / per_state), 50, 300);
  const json batch = alternating(states);
  // Batches follow one another until a second has passed, so that a read
  // held up by one would show however fast the machine is.
  Answer fed;
  std::atomic<bool> done{false};
  int batches = 0;
  double shortest = 1e9;
  auto fc = daemon_->client();
  fc->set_read_timeout(240, 0);
  const auto started = Clock::now();
  std::thread feeder([&] {
    while (std::chrono::duration<double>(Clock::now() - started).count() < 1.0) {
      const auto t = Clock::now();
      fed = post(*fc, "/v1/streams/" + busy_id + "/states", {{"states", batch}});
      shortest = std::min(shortest, std::chrono::duration<double>(Clock::now() - t).count());
      ++batches;
      if (fed.status != 200) break;
    }
    done = true;
  });
  // While the batches are read and applied, the other stream is read again
  // and again; no read may wait for a batch. A read that did would wait on
  // average half a batch, so about half the reads would take that long; the
  // check is on the 90th percentile, which one read held up by the machine
  // (not by verbd) does not move.
  auto oc = daemon_->client();
  std::vector<double> read_seconds;
  while (!done) {
    const auto t = Clock::now();
    auto a = get(*oc, "/v1/streams/" + other_id);
    ASSERT_EQ(a.status, 200) << a.body.dump();
    read_seconds.push_back(std::chrono::duration<double>(Clock::now() - t).count());
  }
  feeder.join();
  const double took = std::chrono::duration<double>(Clock::now() - started).count();
  ASSERT_EQ(fed.status, 200) << fed.body.dump();
  EXPECT_EQ(get(*c, "/v1/streams/" + busy_id).body["steps"], 1 + kProbe + states * batches);
  ASSERT_GE(read_seconds.size(), 10u) << "the other stream was read only " << read_seconds.size() << " times";
  std::sort(read_seconds.begin(), read_seconds.end());
  const double p90 = read_seconds[(read_seconds.size() - 1) * 9 / 10], slowest = read_seconds.back();
  EXPECT_LT(p90, shortest / 2) << "of " << read_seconds.size() << " reads of the other stream the 90th percentile took "
                               << p90 << " s (the slowest " << slowest << " s), the shortest of " << batches
                               << " batches " << shortest << " s";
  std::cout << "[ stream isolation ] " << batches << " batches of " << states << " states in " << took
            << " s (shortest " << shortest << " s), " << read_seconds.size()
            << " reads of the other stream, 90th percentile " << p90 << " s, slowest " << slowest << " s\n";
  EXPECT_EQ(del(*c, "/v1/streams/" + busy_id).status, 204);
  EXPECT_EQ(del(*c, "/v1/streams/" + other_id).status, 204);
}

}  // namespace
}  // namespace verbd::testing
