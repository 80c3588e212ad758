// What `verbd serve` and `verbd worker` do alike as they start: the signal
// mask both take SIGTERM/SIGINT through, how a start-up failure is told,
// the checks of the lease flags both have, and the log line of a stored
// demonstration left out of training.
#pragma once

#include <signal.h>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "api/api.h"
#include "storage/training_exclusions.h"

namespace verbd::server {

// Blocks SIGTERM and SIGINT and ignores SIGPIPE; the set blocked, for the
// caller to take them synchronously (sigtimedwait). Call it before any
// thread exists, so that every thread inherits the mask.
sigset_t block_stop_signals();

// A start-up failure of `command` ("verbd serve"): logged as "cannot start"
// and printed on stderr; the returned function gives the exit code, 1.
std::function<int(const std::string&)> start_failure(api::LogSink log, const std::string& command);

// Why --lease-seconds / --lease-renew-seconds are refused, or nothing: a
// renewal must come within half a lease, so that one late renewal does not
// lose the job.
std::optional<std::string> lease_flags_error(double lease_seconds, double renew_seconds);

// storage::StoreOptions::on_excluded: a warning for each stored
// demonstration that today's work limits leave out of training.
storage::TrainingExclusions::OnExcluded log_excluded_demonstration(api::LogSink log);

// jobs::TrainerOptions::on_left_out: a warning for each success left out of
// its verb's signature (its alignment past --max-alignment-work).
std::function<void(std::int64_t, std::int64_t, const std::string&)> log_left_out_of_signature(api::LogSink log);

}  // namespace verbd::server
