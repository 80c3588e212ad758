// Runs the verbd binary (VERBD_BINARY) as a user would, for the CLI tests,
// and other command lines (run_shell).
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace verbd::testing {

struct CommandResult {
  int status = -1;   // exit status, -1 when it did not exit normally
  std::string out;   // stdout (and stderr when asked)
};

// A shell command line; its stdout (redirect stderr in `cmd` to get it too).
inline CommandResult run_shell(const std::string& cmd) {
  CommandResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// `verbd <args>`; stderr joins stdout when `with_stderr`, else is dropped.
inline CommandResult run_verbd(const std::string& args, bool with_stderr) {
  return run_shell(std::string(VERBD_BINARY) + " " + args + (with_stderr ? " 2>&1" : " 2>/dev/null"));
}

}  // namespace verbd::testing
