// instance_id: the name a process goes by in the store's claims (execution
// leases, training claims): host, pid and 64 random bits, `sep` between them.
// The random part matters: in a container every restart is pid 1 on the
// same host name, and a new process must not take a dead one's claims for
// its own.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <random>
#include <string>

namespace verbd::jobs {

inline std::string instance_id(char sep) {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  std::random_device rd;
  char random[17];
  std::snprintf(random, sizeof random, "%08x%08x", rd(), rd());
  return std::string(host) + sep + std::to_string(static_cast<long>(getpid())) + sep + random;
}

}  // namespace verbd::jobs
