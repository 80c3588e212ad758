// Issue #17: a scenario file with a byte that is not UTF-8 is a clear error
// of the CLI naming the file, line and column, never a crash; through the
// real binary, for each command that reads scenario files.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "support/run_binary.h"

namespace {

TEST(ScenarioFileUtf8, InvalidBytesAreAnErrorNamingTheLine) {
  const auto dir = std::filesystem::temp_directory_path() / ("verbd-cli-utf8-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string file = (dir / "go.yaml").string();
  {
    std::ofstream out(file, std::ios::binary);
    out << "start:\n  - name: pers\xFFon\n    className: agent\n    attributes: {x: 50, y: 50}\n"
           "  - {name: place, className: obstacle, attributes: {x: 60, y: 50}}\n"
           "actions: [person 1000]\n";
  }
  for (const std::string& cmd : {"simulate --scenarios " + file,
                                "simulate --scenarios " + file + " --teacher --verb go"}) {
    auto r = verbd::testing::run_verbd(cmd, true);
    EXPECT_EQ(r.status, 1) << cmd << "\n" << r.out;
    EXPECT_NE(r.out.find("go.yaml:2:15"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("invalid UTF-8"), std::string::npos) << r.out;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
