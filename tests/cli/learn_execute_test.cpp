// `verbd learn` then `verbd execute`, run as a user would: on a generated
// scenario file, through the real binary.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <unistd.h>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/wait.h>

namespace {

struct CommandResult {
  int status = -1;
  std::string out;
};

CommandResult run(const std::string& args) {
  CommandResult r;
  const std::string cmd = std::string(VERBD_BINARY) + " " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

class LearnExecute : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("verbd-cli-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    scenarios_ = (dir_ / "go.yaml").string();
    model_ = (dir_ / "go.json").string();
    ASSERT_EQ(run("scenarios generate --verb go --count 6 --seed 4 --out " + scenarios_).status, 0);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
  std::string scenarios_, model_;
};

TEST_F(LearnExecute, FromAScenarioFileToAnExecutedVerb) {
  const CommandResult learn = run("learn --verb go --scenarios " + scenarios_ + " --out " + model_);
  ASSERT_EQ(learn.status, 0) << learn.out;
  const auto model = nlohmann::json::parse(std::ifstream(model_), nullptr, false);
  EXPECT_EQ(model["format"], "verbd.verb-model/1");
  EXPECT_EQ(model["verb"], "go");
  EXPECT_EQ(model["positive"]["format"], "verbd.vfsm/1");

  const CommandResult ex = run("execute --verb go --model " + model_ + " --scenarios " + scenarios_ + " --index 2 --json");
  ASSERT_EQ(ex.status, 0);
  const auto out = nlohmann::json::parse(ex.out, nullptr, false);
  ASSERT_TRUE(out.is_object()) << ex.out;
  EXPECT_EQ(out["label"], "success");
  EXPECT_EQ(out["trajectory"]["steps"].size(), out["actions"].size() + 1);
}

TEST_F(LearnExecute, BadUseIsAClearError) {
  ASSERT_EQ(run("learn --verb go --scenarios " + scenarios_ + " --out " + model_).status, 0);
  EXPECT_EQ(run("execute --verb avoid --model " + model_ + " --scenarios " + scenarios_).status, 2);
  EXPECT_EQ(run("execute --verb go --model " + model_ + " --scenarios " + scenarios_ + " --index 99").status, 2);
  EXPECT_EQ(run("execute --verb go --model /nonexistent --scenarios " + scenarios_).status, 1);
  EXPECT_NE(run("execute --verb go --model " + model_ + " --scenarios " + scenarios_ + " --planner ml").status, 0);
}

}  // namespace
