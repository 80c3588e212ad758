// Runs a piece of work in a forked child process, so that its wall time, its
// peak memory and a time limit apply to it alone: the pool runner of
// `verbd classify-cv` measures each data set and method this way.
//
// The parent must not hold threads that the child needs (fork copies only the
// calling thread); the child's body may start its own. Not thread-safe.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace verbd::cli {

struct ChildOutcome {
  enum class Status { kOk, kTimedOut, kFailed } status = Status::kFailed;
  std::string output;             // what the body returned (kOk)
  std::string why;                // kFailed: the exit code or signal; kTimedOut: the limit
  double seconds = 0;             // wall time until the child ended or was killed
  std::int64_t peak_rss_bytes = 0;  // the child's maximum resident set (getrusage)
};

// Forks; the child runs `body` and sends back its result through a pipe. A
// child still running after `limit_seconds` (0 = no limit) is killed.
ChildOutcome run_in_child(const std::function<std::string()>& body, double limit_seconds);

}  // namespace verbd::cli
