// `verbd classify-cv --data POOL` run as a user would, on a pool written here
// (two small sets and one that does not read), and the child-process runner
// that measures each set and method on its own.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "server/child_run.h"
#include "support/run_binary.h"

namespace {

namespace fs = std::filesystem;
using verbd::cli::ChildOutcome;
using verbd::cli::run_in_child;

// A class file: `n` episodes, fluent `first` then `second`, and a noise
// fluent whose place varies.
void write_class(const fs::path& file, const std::string& first, const std::string& second, int n) {
  std::ofstream out(file);
  for (int i = 0; i < n; ++i) {
    const int shift = i % 3;
    out << "(" << i + 1 << "\n (\n"
        << "(\"" << first << "(x)\" " << shift << " " << shift + 3 << ")\n"
        << "(\"" << second << "(x)\" " << shift + 4 << " " << shift + 7 << ")\n"
        << "(\"noise(x)\" " << (i * 5) % 9 << " " << (i * 5) % 9 + 2 << ")\n )\n)\n";
  }
}

class ClassifyPool : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("verbd-pool-cli-" + std::to_string(::getpid()));
    for (const char* set : {"order", "order-again"}) {
      fs::create_directories(dir_ / set);
      write_class(dir_ / set / "up.lisp", "a", "b", 6);
      write_class(dir_ / set / "down.lisp", "b", "a", 6);
    }
    fs::create_directories(dir_ / "broken");
    std::ofstream(dir_ / "broken" / "x.lisp") << "(1 ( (\"p(x)\" 3";
    std::ofstream(dir_ / "NOTICE.md")
        << "- The authors' Java reached, k-NN / signature: order 91.00 / 92.50 %.\n";
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(ClassifyPool, OneRowPerSetAndMethodWithTheAuthorsFigureAndTheBrokenSetReported) {
  const auto r = verbd::testing::run_verbd(
      "classify-cv --data " + dir_.string() + " --folds 3 --threads 1 --json", false);
  EXPECT_EQ(r.status, 1) << "a set that did not run makes the exit code 1";
  const auto j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_TRUE(j.is_object()) << r.out;
  EXPECT_EQ(j["format"], "verbd.classify-pool/1");
  ASSERT_EQ(j["cells"].size(), 6u);  // broken, order, order-again × signature, knn
  const auto& broken = j["cells"][0];
  EXPECT_EQ(broken["set"], "broken");
  EXPECT_FALSE(broken["finished"]);
  EXPECT_NE(broken["why"].get<std::string>().find("x.lisp"), std::string::npos) << broken.dump();
  for (std::size_t i = 2; i < 6; ++i) {
    const auto& c = j["cells"][i];
    EXPECT_TRUE(c["finished"]) << c.dump();
    EXPECT_EQ(c["instances"], 12);
    EXPECT_EQ(c["classes"], 2);
    EXPECT_DOUBLE_EQ(c["accuracy"].get<double>(), 1.0) << c.dump();  // order decides
    EXPECT_GT(c["peak_rss_bytes"].get<std::int64_t>(), 0);
    EXPECT_GT(c["seconds"].get<double>(), 0);
  }
  EXPECT_EQ(j["cells"][2]["method"], "signature");
  EXPECT_DOUBLE_EQ(j["cells"][2]["authors"].get<double>(), 0.925);
  EXPECT_DOUBLE_EQ(j["cells"][3]["authors"].get<double>(), 0.91);
  EXPECT_FALSE(j["cells"][4].contains("authors"));
}

TEST_F(ClassifyPool, SetsRestrictTheRunAndASweepIsRanked) {
  const auto r = verbd::testing::run_verbd(
      "classify-cv --data " + dir_.string() + " --sets order,order-again --folds 3 --sweep", false);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("knn settings by mean rank over the 2 sets"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("k=10 vote=dudani"), std::string::npos);
  EXPECT_NE(r.out.find("(the setting run)"), std::string::npos);
  EXPECT_EQ(r.out.find("broken"), std::string::npos);
  const auto bad = verbd::testing::run_verbd("classify-cv --data " + dir_.string() + " --sets nope", false);
  EXPECT_EQ(bad.status, 2);
}

TEST(ChildRun, ReturnsTheBodysOutputAndItsPeakMemory) {
  const auto o = run_in_child(
      [] {
        std::vector<char> big(256u << 20);
        std::memset(big.data(), 1, big.size());  // resident, not just reserved
        return std::string("done ") + std::to_string(big[12345]);
      },
      0);
  ASSERT_EQ(o.status, ChildOutcome::Status::kOk) << o.why;
  EXPECT_EQ(o.output, "done 1");
  EXPECT_GE(o.peak_rss_bytes, std::int64_t{256} << 20);
}

TEST(ChildRun, ABodyPastTheLimitIsKilledAndOneThatFailsIsReported) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto slow = run_in_child(
      [] {
        ::sleep(30);
        return std::string("late");
      },
      0.5);
  EXPECT_EQ(slow.status, ChildOutcome::Status::kTimedOut);
  EXPECT_TRUE(slow.output.empty());
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10);
  const auto thrown = run_in_child([]() -> std::string { throw std::runtime_error("no"); }, 0);
  EXPECT_EQ(thrown.status, ChildOutcome::Status::kFailed);
  EXPECT_EQ(thrown.why, "exit code 4");
}

}  // namespace
