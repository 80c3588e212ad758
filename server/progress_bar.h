// Progress of a long CLI run on stderr: on a terminal, a bar redrawn at most
// five times a second (done jobs, share of units, elapsed and estimated time
// left) with each finished job's line printed above it; otherwise one line
// per finished job, so that logs stay readable. Thread-safe: workers report
// concurrently.
#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace verbd::cli {

// "12.3s", "4m05s", "2h07m".
std::string format_duration(double seconds);

class ProgressBar {
 public:
  // `name` prefixes each job line ("verbd teach-experiment: [3/10] …");
  // `total_units` are the steps the bar fills with; the bar calls jobs and
  // units by the plural nouns given ("trajectories", "episodes").
  ProgressBar(std::string name, std::size_t jobs, std::int64_t total_units, std::string jobs_noun,
              std::string units_noun);

  void unit();                           // one more unit done
  void job_done(const std::string& line);  // one more job done, described by `line`
  void end();                            // leaves the terminal's line clean

 private:
  void draw(bool force);

  using Clock = std::chrono::steady_clock;
  std::mutex mu_;
  std::string name_, jobs_noun_, units_noun_;
  bool tty_;
  std::size_t jobs_, done_jobs_ = 0;
  std::int64_t total_, done_units_ = 0;
  Clock::time_point start_, last_draw_{};
};

}  // namespace verbd::cli
