#include "server/process_start.h"

#include <iostream>

namespace verbd::server {

sigset_t block_stop_signals() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal(SIGPIPE, SIG_IGN);
  return signals;
}

std::function<int(const std::string&)> start_failure(api::LogSink log, const std::string& command) {
  return [log = std::move(log), command](const std::string& what) {
    if (log) log(api::LogLevel::kError, {{"msg", "cannot start"}, {"error", what}});
    std::cerr << command << ": " << what << "\n";
    return 1;
  };
}

std::optional<std::string> lease_flags_error(double lease_seconds, double renew_seconds) {
  if (renew_seconds * 2 > lease_seconds) {
    return "--lease-renew-seconds must be at most half of --lease-seconds (a late renewal must not lose the job)";
  }
  return std::nullopt;
}

std::function<void(std::int64_t, std::int64_t, const std::string&)> log_left_out_of_signature(api::LogSink log) {
  return [log = std::move(log)](std::int64_t verb_id, std::int64_t id, const std::string& why) {
    if (log) {
      log(api::LogLevel::kWarn, {{"msg", "demonstration left out of its verb's signature: over the work limits"},
                                 {"verb_id", verb_id}, {"demonstration", id}, {"why", why}});
    }
  };
}

storage::TrainingExclusions::OnExcluded log_excluded_demonstration(api::LogSink log) {
  return [log = std::move(log)](const std::string& verb, std::int64_t id, const std::string& why) {
    if (log) {
      log(api::LogLevel::kWarn, {{"msg", "stored demonstration left out of training: over the work limits"},
                                 {"verb", verb}, {"demonstration", id}, {"why", why}});
    }
  };
}

}  // namespace verbd::server
