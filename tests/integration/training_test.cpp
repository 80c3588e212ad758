// Training off the write path, over HTTP (issue #16): a write answers with
// the change that will include it and, with ?wait=, the model versions that
// do; a wait that ends first answers pending (never an error); bounded
// waits; GET …/model's counters, ETag and 304; the model-ready event; a job
// submitted right after a labelled upload plans with a model that includes
// it; the trainer's metrics.
#include <gtest/gtest.h>

#include <condition_variable>
#include <mutex>
#include <thread>

#include "core/sim/scenario.h"
#include "support/open_field.h"
#include "shared_daemon.h"
#include "support/teacher_states.h"

namespace verbd::testing {
namespace {

using verbd::testing::open_field;

json go_trace(const std::string& agent, const std::string& place, int n) { return {{"states", go_states(agent, place, n)}}; }

json labelled(const std::string& label, int n) {
  return {{"label", label}, {"binding", {{"agent", "r2"}, {"place", "home"}}}, {"trace", go_trace("r2", "home", n)}};
}

std::string header(const Answer& a, const std::string& name) {
  auto it = a.headers.find(name);
  return it == a.headers.end() ? "" : it->second;
}

class TrainingTest : public SharedDaemonTest<TrainingTest> {
 protected:
  static void SetUpTestSuite() {
    ASSERT_TRUE(start_daemon("training", {"--workers", "1", "--max-training-wait-seconds", "20"}));
  }
  static void make_verb(httplib::Client& c, const std::string& name) {
    ASSERT_EQ(post(c, "/v1/verbs", {{"name", name}, {"roles", {"agent", "place"}}}).status, 201);
  }
};

TEST_F(TrainingTest, AWaitingUploadAnswersWithTheVersionsThatIncludeIt) {
  auto c = daemon_->client();
  make_verb(*c, "rw");
  auto up = post(*c, "/v1/verbs/rw/demonstrations?wait=10s", labelled("success", 3));
  ASSERT_EQ(up.status, 201) << up.body.dump();
  const json& t = up.body["training"];
  EXPECT_EQ(t["change"], 1) << up.body.dump();
  EXPECT_EQ(t["trained_through"], 1);
  EXPECT_EQ(t["pending"], false);
  EXPECT_EQ(t["wait"], "included");
  EXPECT_EQ(up.body["models"], json({{"signature", 1}, {"vfsm-positive", 1}, {"vfsm-negative", 1}}));
  // Read your write: the model includes it.
  auto m = get(*c, "/v1/verbs/rw/model");
  ASSERT_EQ(m.status, 200) << m.body.dump();
  EXPECT_EQ(m.body["version"], up.body["models"]["signature"]);
  EXPECT_EQ(m.body["trained_on"], json::array({up.body["id"]}));
  EXPECT_EQ(m.body["trained_through"], 1);
  EXPECT_EQ(m.body["changes"], 1);
  EXPECT_EQ(m.body["pending"], false);
  auto vm = get(*c, "/v1/verbs/rw/model?kind=vfsm");
  EXPECT_EQ(vm.body["trained_through"], 1);
  EXPECT_EQ(vm.body["positive"]["trained_on"], json::array({up.body["id"]}));

  // An unlabelled upload changes no model: nothing to wait for.
  auto plain = post(*c, "/v1/verbs/rw/demonstrations?wait=10s", {{"trace", go_trace("r2", "home", 2)}});
  ASSERT_EQ(plain.status, 201);
  EXPECT_EQ(plain.body["training"]["change"], 0) << plain.body.dump();
  EXPECT_EQ(plain.body["training"]["pending"], false);

  // A labelling waits the same way.
  const std::string label = "/v1/demonstrations/" + std::to_string(plain.body["id"].get<std::int64_t>()) + "/label";
  auto relabelled = put(*c, label + "?wait=10s", {{"label", "violation"}});
  ASSERT_EQ(relabelled.status, 200) << relabelled.body.dump();
  EXPECT_EQ(relabelled.body["training"]["change"], 2);
  EXPECT_EQ(relabelled.body["training"]["pending"], false);
  EXPECT_EQ(relabelled.body["models"]["vfsm-negative"], 2);
  EXPECT_EQ(relabelled.body["models"]["signature"], 1) << "a violation trains no signature";

  // An idempotent replay answers the same shape, from the training state now.
  const httplib::Headers key{{"Idempotency-Key", "rw-upload"}};
  auto first = post(*c, "/v1/verbs/rw/demonstrations?wait=10s", labelled("success", 4), key);
  auto again = post(*c, "/v1/verbs/rw/demonstrations?wait=10s", labelled("success", 4), key);
  ASSERT_EQ(first.status, 201);
  ASSERT_EQ(again.status, 201);
  EXPECT_EQ(header(again, "Idempotency-Replayed"), "true");
  EXPECT_EQ(again.body["training"]["change"], first.body["training"]["change"]);
  EXPECT_EQ(again.body["training"]["pending"], false);
  EXPECT_EQ(again.body["models"], first.body["models"]);

  // A delete answers 204 with the training state as headers.
  auto gone = del(*c, "/v1/demonstrations/" + std::to_string(first.body["id"].get<std::int64_t>()) + "?wait=10s");
  EXPECT_EQ(gone.status, 204);
  EXPECT_EQ(header(gone, "Training-Pending"), "false");
  EXPECT_EQ(header(gone, "Training-Wait"), "included");
  EXPECT_EQ(header(gone, "Training-Change"), header(gone, "Training-Trained-Through"));
  EXPECT_EQ(get(*c, "/v1/verbs/rw/model").body["trained_on"], json::array({up.body["id"]}));
  // The versions list: each version's diff to the one before.
  auto hist = get(*c, "/v1/verbs/rw/model/versions");
  ASSERT_EQ(hist.status, 200);
  ASSERT_EQ(hist.body["versions"].size(), 3u) << hist.body.dump();
  EXPECT_EQ(hist.body["versions"][0]["added"], json::array({up.body["id"]}));
  EXPECT_EQ(hist.body["versions"][0]["count"], 1);
  EXPECT_EQ(hist.body["versions"][1]["added"], json::array({first.body["id"]}));
  EXPECT_EQ(hist.body["versions"][2]["removed"], json::array({first.body["id"]}));
  EXPECT_EQ(hist.body["versions"][2]["count"], 1);
  EXPECT_FALSE(hist.body["versions"][0].contains("trained_on"));
}

TEST_F(TrainingTest, AnImportWaitsOnceForAllItsDemonstrations) {
  auto c = daemon_->client();
  make_verb(*c, "imp");
  const std::string lisp = "(e1 ((\"Near(a,b)\" 0 2) (\"Touch(a,b)\" 1 3)))\n(e2 ((\"Near(a,b)\" 0 3)))\n";
  auto a = post_raw(*c, "/v1/verbs/imp:import?binding=agent:a,place:b&wait=10s", lisp, "text/plain");
  ASSERT_EQ(a.status, 201) << a.body.dump();
  EXPECT_EQ(a.body["imported"], 2);
  EXPECT_EQ(a.body["training"]["change"], 1) << "one change for the whole import";
  EXPECT_EQ(a.body["training"]["pending"], false);
  EXPECT_EQ(a.body["models"]["signature"], 1);
  EXPECT_EQ(get(*c, "/v1/verbs/imp/model").body["trained_on"], a.body["demonstrations"]);
}

TEST_F(TrainingTest, WithoutAWaitTheAnswerComesAtOnceAndALaterReadShowsTheModel) {
  auto c = daemon_->client();
  make_verb(*c, "later");
  auto up = post(*c, "/v1/verbs/later/demonstrations?wait=0", labelled("success", 3));
  ASSERT_EQ(up.status, 201) << up.body.dump();
  const auto change = up.body["training"]["change"].get<std::int64_t>();
  EXPECT_EQ(change, 1);
  // wait=0 never blocks: included only if the build was already done.
  const std::string how = up.body["training"]["wait"].get<std::string>();
  EXPECT_TRUE(how == "timeout" || how == "included") << how;
  EXPECT_EQ(up.body["training"]["pending"], how == "timeout");
  EXPECT_EQ(up.body.contains("models"), how == "included");
  auto no_wait = post(*c, "/v1/verbs/later/demonstrations", labelled("success", 4));
  ASSERT_EQ(no_wait.status, 201);
  EXPECT_FALSE(no_wait.body["training"].contains("wait")) << no_wait.body.dump();
  EXPECT_EQ(no_wait.body["training"]["change"], 2);
  // The trainer catches up on its own.
  // (pending stays true until the build that stored the models has finished.)
  const json m = wait_for(*c, "/v1/verbs/later/model",
                          [](const json& j) { return j.value("trained_through", 0) >= 2 && !j.value("pending", true); });
  EXPECT_EQ(m["trained_on"], json({up.body["id"], no_wait.body["id"]}));
  EXPECT_EQ(m["changes"], 2);
}

TEST_F(TrainingTest, AWaitIsBoundedAndMalformedWaitsAreRefused) {
  auto c = daemon_->client();
  make_verb(*c, "bounded");
  auto over = post(*c, "/v1/verbs/bounded/demonstrations?wait=21s", labelled("success", 3));
  expect_problem(over, 400, "wait");
  EXPECT_NE(over.body.value("detail", "").find("--max-training-wait-seconds"), std::string::npos) << over.body.dump();
  EXPECT_NE(over.body.value("detail", "").find("20"), std::string::npos) << over.body.dump();
  for (const char* bad : {"-1", "10x", "s", "1.2.3", "ms", "", "1e3"}) {
    expect_problem(post(*c, std::string("/v1/verbs/bounded/demonstrations?wait=") + bad, labelled("success", 3)), 400,
                   "wait");
  }
  expect_problem(put(*c, "/v1/demonstrations/1/label?wait=99", {{"label", "success"}}), 400, "wait");
  expect_problem(del(*c, "/v1/demonstrations/1?wait=forever"), 400, "wait");
  // Nothing was stored by the refused requests.
  EXPECT_EQ(get(*c, "/v1/verbs/bounded").body["demonstrations"], 0);
  for (const char* good : {"20s", "500ms", "1.5", "0"}) {
    EXPECT_EQ(post(*c, std::string("/v1/verbs/bounded/demonstrations?wait=") + good, labelled("success", 3)).status, 201)
        << good;
  }
}

TEST_F(TrainingTest, TheModelHasAnETagAndAnUnchangedOneAnswers304) {
  auto c = daemon_->client();
  make_verb(*c, "tagged");
  // Waits as long as the daemon allows (a sanitizer build on a loaded machine
  // is slow): the tags below are of the built model.
  auto first = post(*c, "/v1/verbs/tagged/demonstrations?wait=20s", labelled("success", 3));
  ASSERT_EQ(first.status, 201);
  ASSERT_EQ(first.body["training"]["wait"], "included") << first.body.dump();
  for (const std::string path : {"/v1/verbs/tagged/model", "/v1/verbs/tagged/model?kind=vfsm"}) {
    auto m = get(*c, path);
    ASSERT_EQ(m.status, 200);
    const std::string etag = header(m, "ETag");
    ASSERT_GE(etag.size(), 3u);
    EXPECT_EQ(etag.front(), '"');
    EXPECT_EQ(etag.back(), '"');
    EXPECT_EQ(header(get(*c, path), "ETag"), etag) << "the same answer, the same tag";
    auto same = c->Get(path, {{"If-None-Match", etag}});
    ASSERT_TRUE(same);
    EXPECT_EQ(same->status, 304);
    EXPECT_TRUE(same->body.empty());
    auto listed = c->Get(path, {{"If-None-Match", "\"other\", " + etag}});
    EXPECT_EQ(listed->status, 304);
    EXPECT_EQ(c->Get(path, {{"If-None-Match", "\"other\""}})->status, 200);
  }
  const std::string old = header(get(*c, "/v1/verbs/tagged/model"), "ETag");
  auto second = post(*c, "/v1/verbs/tagged/demonstrations?wait=20s", labelled("success", 5));
  ASSERT_EQ(second.status, 201);
  ASSERT_EQ(second.body["training"]["wait"], "included") << second.body.dump();
  auto changed = c->Get("/v1/verbs/tagged/model", {{"If-None-Match", old}});
  ASSERT_TRUE(changed);
  EXPECT_EQ(changed->status, 200);
  EXPECT_NE(changed->get_header_value("ETag"), old);
}

TEST_F(TrainingTest, AModelReadyEventFollowsAnUpload) {
  auto c = daemon_->client();
  make_verb(*c, "events");
  ASSERT_EQ(post(*c, "/v1/verbs/events/demonstrations?wait=10s", labelled("success", 3)).status, 201);

  std::mutex mu;
  std::condition_variable cv;
  std::string text;
  std::int64_t wanted = -1;  // the change to see, once uploaded
  auto reader = std::thread([&] {
    auto sc = daemon_->client();
    sc->set_read_timeout(30, 0);
    sc->Get("/v1/verbs/events/model/events", [&](const char* data, std::size_t n) {
      std::lock_guard lock(mu);
      text.append(data, n);
      cv.notify_all();
      // Seen the event it waits for: close the stream.
      return wanted < 0 || text.find("\"trained_through\":" + std::to_string(wanted)) == std::string::npos;
    });
  });
  {
    // The current state comes at once.
    std::unique_lock lock(mu);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(30), [&] { return text.find("\n\n") != std::string::npos; }));
    EXPECT_NE(text.find("event: model-ready"), std::string::npos) << text;
    EXPECT_NE(text.find("id: 1\n"), std::string::npos) << text;
    EXPECT_NE(text.find("\"trained_through\":1"), std::string::npos) << text;
  }
  auto up = post(*c, "/v1/verbs/events/demonstrations", labelled("success", 4));
  ASSERT_EQ(up.status, 201);
  const auto change = up.body["training"]["change"].get<std::int64_t>();
  {
    std::unique_lock lock(mu);
    wanted = change;
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(30), [&] {
      return text.find("\"trained_through\":" + std::to_string(change)) != std::string::npos;
    })) << text;
    EXPECT_NE(text.find("id: " + std::to_string(change) + "\n"), std::string::npos) << text;
    EXPECT_NE(text.find("\"versions\":{\"signature\":2"), std::string::npos) << text;
  }
  reader.join();
  expect_problem(get(*c, "/v1/verbs/nope/model/events"), 404);
  expect_problem(get(*c, "/v1/verbs/events/model/events", {{"Last-Event-ID", "x"}}), 400);
}

TEST_F(TrainingTest, AJobSubmittedRightAfterALabelledUploadPlansWithAModelThatIncludesIt) {
  auto c = daemon_->client();
  make_verb(*c, "go");
  auto set = post(*c, "/v1/scenarios", {{"name", "one"}, {"scenarios", {sim::scenario_to_json(open_field(2, 0))}}});
  ASSERT_EQ(set.status, 201) << set.body.dump();
  // The verb has no model yet: before #16 an execution was refused (409); with training pending it is accepted and waits.
  auto up = post(*c, "/v1/verbs/go/demonstrations",
                 {{"label", "success"}, {"binding", {{"agent", "person"}, {"place", "place"}}},
                  {"trace", {{"states", teacher_states(open_field(2, 0))}}}});
  ASSERT_EQ(up.status, 201) << up.body.dump();
  auto job = post(*c, "/v1/verbs/go/executions",
                  {{"scenario", set.body["id"]}, {"iterations", 50}, {"max_actions", 5}});
  ASSERT_EQ(job.status, 202) << job.body.dump();
  const std::string path = job.headers.find("Location")->second;
  const json done = wait_for(*c, path, [](const json& j) {
    const std::string s = j.value("status", "");
    return s == "succeeded" || s == "failed" || s == "cancelled";
  });
  EXPECT_EQ(done["status"], "succeeded") << done.dump();
  auto m = get(*c, "/v1/verbs/go/model?kind=vfsm");
  ASSERT_EQ(m.status, 200);
  EXPECT_EQ(m.body["positive"]["trained_on"], json::array({up.body["id"]}));
  EXPECT_EQ(done["model_version"], m.body["version"]) << "the job planned with the model that includes the upload";
  EXPECT_EQ(done["model_version"], 2);  // vfsm-positive 1 + vfsm-negative 1
  // A verb with no labelled demonstration and nothing pending is still refused.
  make_verb(*c, "idle");
  expect_problem(post(*c, "/v1/verbs/idle/executions",
                      {{"scenario", set.body["id"]}, {"binding", {{"agent", "person"}, {"place", "place"}}}}),
                 409);
}

TEST_F(TrainingTest, MetricsCountTheTrainersBuildsAndQueue) {
  auto c = daemon_->client();
  make_verb(*c, "metered");
  ASSERT_EQ(post(*c, "/v1/verbs/metered/demonstrations?wait=10s", labelled("success", 3)).status, 201);
  auto m = c->Get("/metrics");
  ASSERT_TRUE(m);
  for (const char* series : {"\nverbd_training_queue_length ", "\nverbd_training_waiting_requests ",
                             "\nverbd_training_builds_total{result=\"ok\"} ",
                             "\nverbd_training_builds_total{result=\"failed\"} 0\n",
                             "\nverbd_training_build_seconds_bucket{kind=\"signature\",le=\"+Inf\"} ",
                             "\nverbd_training_build_seconds_count{kind=\"vfsm-positive\"} ",
                             "\nverbd_training_build_seconds_sum{kind=\"vfsm-negative\"} ",
                             "\nverbd_trainer_memory_bytes ", "\nverbd_trainer_evictions_total "}) {
    EXPECT_NE(m->body.find(series), std::string::npos) << series;
  }
  EXPECT_EQ(m->body.find("\nverbd_training_builds_total{result=\"ok\"} 0\n"), std::string::npos);
}

// Past --max-training-waiters the request does not wait: it answers at once, pending, and says why.
TEST(TrainingWaiters, PastTheBoundARequestAnswersAtOnceAndSaysSo) {
  const std::string dir = temp_dir("waiters");
  Daemon d(dir + "/verbd.db", {"--max-training-waiters", "0"});
  ASSERT_TRUE(d.start());
  auto c = d.client();
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "busy"}, {"roles", {"agent", "place"}}}).status, 201);
  int refused = 0;
  for (int n = 1; n <= 8; ++n) {
    auto up = post(*c, "/v1/verbs/busy/demonstrations?wait=10s", labelled("success", n));
    ASSERT_EQ(up.status, 201) << up.body.dump();
    const std::string how = up.body["training"]["wait"].get<std::string>();
    EXPECT_NE(how, "timeout");
    if (how == "refused-busy") ++refused;
  }
  EXPECT_GT(refused, 0) << "the trainer built every upload before its answer was written";
  EXPECT_EQ(d.terminate(), 0);
  std::filesystem::remove_all(dir);
}

// --max-trainer-memory-mb 0: the trainer keeps no verb state between builds
// (each is evicted and counted), and uploads still train their models.
TEST(TrainerMemory, WithNoBudgetEveryStateIsEvictedAndTheModelsStillTrain) {
  const std::string dir = temp_dir("trainer-memory");
  Daemon d(dir + "/verbd.db", {"--max-trainer-memory-mb", "0"});
  ASSERT_TRUE(d.start());
  auto c = d.client();
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "forgetful"}, {"roles", {"agent", "place"}}}).status, 201);
  for (int n = 1; n <= 3; ++n) {
    auto up = post(*c, "/v1/verbs/forgetful/demonstrations?wait=10s", labelled("success", n));
    ASSERT_EQ(up.status, 201) << up.body.dump();
    EXPECT_EQ(up.body["training"]["pending"], false) << up.body.dump();
  }
  auto model = get(*c, "/v1/verbs/forgetful/model");
  ASSERT_EQ(model.status, 200) << model.body.dump();
  EXPECT_EQ(model.body["trained_on"].size(), 3u);
  EXPECT_EQ(model.body["pending"], false);
  auto m = c->Get("/metrics");
  ASSERT_TRUE(m);
  EXPECT_NE(m->body.find("\nverbd_trainer_memory_bytes 0\n"), std::string::npos);
  EXPECT_EQ(m->body.find("\nverbd_trainer_evictions_total 0\n"), std::string::npos) << "evictions are counted";
  EXPECT_EQ(d.terminate(), 0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace verbd::testing
