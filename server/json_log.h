// JSON logging for the daemon: one object per line on stderr,
// {"time", "level", "msg", …fields}, via spdlog. The sink is the API's
// LogSink, so request logs carry their request id.
//
// make_json_logger() configures spdlog's default logger once at start-up;
// the returned sink is thread-safe.
#pragma once

#include <string>

#include "api/api.h"

namespace verbd::server {

// Installs the JSON logger at `level` (debug|info|warn|error|off).
api::LogSink make_json_logger(const std::string& level);

}  // namespace verbd::server
