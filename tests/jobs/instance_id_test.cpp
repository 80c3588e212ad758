// The name a process claims under (server/jobs/instance_id.h). In a
// container every restart is pid 1 on the same host name: two processes
// with one host and one pid must still be told apart, or a restarted
// worker would renew — and finish — the jobs its dead predecessor held.
#include <gtest/gtest.h>

#include <unistd.h>

#include <regex>
#include <set>
#include <string>

#include "server/jobs/instance_id.h"

namespace verbd::jobs {
namespace {

TEST(InstanceIdTest, HostAndPidAreNotEnoughToTellTwoInstancesApart) {
  // Same host, same pid: what a restarted container presents.
  std::set<std::string> seen;
  for (int i = 0; i < 1000; ++i) EXPECT_TRUE(seen.insert(instance_id(':')).second);
  char host[256] = {};
  ASSERT_EQ(gethostname(host, sizeof host - 1), 0);
  const std::regex shape(std::string(host) + ":" + std::to_string(getpid()) + ":[0-9a-f]{16}");
  EXPECT_TRUE(std::regex_match(*seen.begin(), shape)) << *seen.begin();
  EXPECT_TRUE(std::regex_match(instance_id('/'), std::regex(".*/[0-9]+/[0-9a-f]{16}")));
}

}  // namespace
}  // namespace verbd::jobs
