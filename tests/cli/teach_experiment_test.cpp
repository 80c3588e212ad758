// `verbd teach-experiment`, run as a user would, on a short smoke version
// (go, sig, 2 trajectories on generated scenarios, few UCT iterations): the
// files it writes, well-formed numbers, resuming, and refusing a changed
// configuration.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "support/run_binary.h"

namespace {

namespace fs = std::filesystem;

using verbd::testing::CommandResult;

CommandResult run(const std::string& args) { return verbd::testing::run_verbd(args, true); }

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The CSV without its planning_ms column (a wall time, not deterministic).
std::string without_times(const std::string& csv) {
  std::istringstream in(csv);
  std::string out;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    for (std::size_t k = 0; k < f.size(); ++k) {
      if (k != 3) out += f[k] + ",";
    }
    out += "\n";
  }
  return out;
}

class TeachExperiment : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("verbd-teach-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    out_ = (dir_ / "out").string();
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string args(const std::string& extra = "", int threads = 2, int iterations = 30) const {
    return "teach-experiment --verbs go --models sig --trajectories 2 --scenarios generated --generated 4 "
           "--iterations " + std::to_string(iterations) + " --generalization 3 --threads " +
           std::to_string(threads) + " --seed 3 --out " + out_ + " " + extra;
  }
  fs::path dir_;
  std::string out_;
};

TEST_F(TeachExperiment, WritesWellFormedResultsResumesAndRefusesOtherSettings) {
  const CommandResult first = run(args());
  ASSERT_EQ(first.status, 0) << first.out;
  const fs::path out = out_;
  for (const char* f : {"config.json", "summary.json", "figure.svg", "go/sig/trajectory-0.csv",
                        "go/sig/trajectory-1.csv", "go/sig/trajectory-0.json", "go/sig/trajectory-1.json"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  // Plain progress lines when stderr is not a terminal.
  EXPECT_NE(first.out.find("[2/2] go sig trajectory"), std::string::npos) << first.out;

  // The CSVs: the header, consecutive episodes, rates in [0, 1], no F1 at episode 0.
  for (int n = 0; n < 2; ++n) {
    std::istringstream csv(slurp(out / "go" / "sig" / ("trajectory-" + std::to_string(n) + ".csv")));
    std::string line;
    std::getline(csv, line);
    EXPECT_EQ(line, "episode,scenario,label,planning_ms,precision,recall,f1");
    int expect = 0;
    while (std::getline(csv, line)) {
      std::vector<std::string> f;
      std::stringstream ss(line);
      for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
      if (line.back() == ',') f.push_back("");
      ASSERT_EQ(f.size(), 7u) << line;
      EXPECT_EQ(std::stoi(f[0]), expect++);
      EXPECT_TRUE(f[2] == "success" || f[2] == "violation" || f[2] == "neither") << line;
      EXPECT_GE(std::stod(f[3]), 0.0);
      for (int k = 4; k < 7; ++k) {
        if (f[0] == "0") {
          EXPECT_TRUE(f[static_cast<std::size_t>(k)].empty()) << line;
          continue;
        }
        const double v = std::stod(f[static_cast<std::size_t>(k)]);
        EXPECT_GE(v, 0.0);
        EXPECT_LE(v, 1.0);
      }
    }
    EXPECT_GE(expect, 2);
  }

  // The summary.
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"), nullptr, false);
  ASSERT_TRUE(summary.is_object());
  ASSERT_EQ(summary["curves"].size(), 1u);
  const auto& c = summary["curves"][0];
  EXPECT_EQ(c["verb"], "go");
  EXPECT_EQ(c["model"], "sig");
  EXPECT_EQ(c["trajectories"], 2);
  int episode = 0;
  for (const auto& p : c["per_episode"]) {
    EXPECT_EQ(p["episode"], episode++);
    EXPECT_EQ(p["n"], 2);
    EXPECT_GE(p["p_success"].get<double>(), 0.0);
    EXPECT_LE(p["p_success"].get<double>(), 1.0);
    EXPECT_GE(p["p_success_se"].get<double>(), 0.0);
    if (p["episode"] == 0) {
      EXPECT_TRUE(p["f1"].is_null());
    } else {
      EXPECT_GE(p["f1"].get<double>(), 0.0);
      EXPECT_LE(p["f1"].get<double>(), 1.0);
    }
  }
  EXPECT_EQ(c["generalization"]["scenarios_per_trajectory"], 3);
  EXPECT_GE(c["generalization"]["success_rate"].get<double>(), 0.0);
  EXPECT_LE(c["generalization"]["success_rate"].get<double>(), 1.0);
  const std::string svg = slurp(out / "figure.svg");
  EXPECT_NE(svg.find("<svg "), std::string::npos);

  // A rerun skips the finished trajectories: their files are untouched.
  const auto csv0 = out / "go" / "sig" / "trajectory-0.csv";
  const auto mtime = fs::last_write_time(csv0);
  const std::string content = slurp(csv0);
  const CommandResult again = run(args());
  ASSERT_EQ(again.status, 0) << again.out;
  EXPECT_NE(again.out.find("skipped 2 finished earlier"), std::string::npos) << again.out;
  EXPECT_NE(again.out.find("running 0"), std::string::npos) << again.out;
  EXPECT_EQ(fs::last_write_time(csv0), mtime);
  EXPECT_EQ(slurp(csv0), content);

  // A deleted trajectory is rerun alone, and gives the same result (deterministic).
  fs::remove(csv0);
  const CommandResult resumed = run(args("", 1));
  ASSERT_EQ(resumed.status, 0) << resumed.out;
  EXPECT_NE(resumed.out.find("skipped 1 finished earlier"), std::string::npos) << resumed.out;
  EXPECT_EQ(without_times(slurp(csv0)), without_times(content));

  // More trajectories in the same folder: only the new one runs, the summary has all three.
  std::string more = args();
  more.replace(more.find("--trajectories 2"), 16, "--trajectories 3");
  const CommandResult grown = run(more);
  ASSERT_EQ(grown.status, 0) << grown.out;
  EXPECT_NE(grown.out.find("skipped 2 finished earlier"), std::string::npos) << grown.out;
  EXPECT_TRUE(fs::exists(out / "go" / "sig" / "trajectory-2.csv"));
  const auto grown_summary = nlohmann::json::parse(slurp(out / "summary.json"), nullptr, false);
  EXPECT_EQ(grown_summary["curves"][0]["trajectories"], 3);

  // Other settings in the same folder are refused, naming what differs.
  const CommandResult other = run(args("", 2, 31));
  EXPECT_EQ(other.status, 2) << other.out;
  EXPECT_NE(other.out.find("refusing to mix settings"), std::string::npos) << other.out;
  EXPECT_NE(other.out.find("iterations: 30 there, 31 now"), std::string::npos) << other.out;
  EXPECT_TRUE(fs::exists(csv0));
}

TEST_F(TeachExperiment, BadArgumentsAreRejected) {
  CommandResult r = run("teach-experiment --verbs go --models knn --scenarios generated --out " + out_);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find("knn"), std::string::npos) << r.out;
  r = run("teach-experiment --verbs fly --scenarios generated --out " + out_);
  EXPECT_NE(r.status, 0);
  r = run("teach-experiment --verbs go --scenarios /nonexistent --out " + out_);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--scenarios"), std::string::npos) << r.out;
  r = run("teach-experiment --verbs go,go --scenarios generated --out " + out_);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("listed twice"), std::string::npos) << r.out;
}

}  // namespace
