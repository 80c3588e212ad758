#include "server/progress_bar.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>

namespace verbd::cli {

std::string format_duration(double seconds) {
  const auto s = static_cast<long>(std::lround(seconds));
  char buf[32];
  if (s >= 3600) {
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  } else if (s >= 60) {
    std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%.1fs", seconds);
  }
  return buf;
}

ProgressBar::ProgressBar(std::string name, std::size_t jobs, std::int64_t total_units, std::string jobs_noun,
                         std::string units_noun)
    : name_(std::move(name)),
      jobs_noun_(std::move(jobs_noun)),
      units_noun_(std::move(units_noun)),
      tty_(isatty(STDERR_FILENO) != 0), jobs_(jobs), total_(total_units), start_(Clock::now()) {}

void ProgressBar::unit() {
  std::lock_guard lock(mu_);
  ++done_units_;
  if (tty_) draw(false);
}

void ProgressBar::job_done(const std::string& line) {
  std::lock_guard lock(mu_);
  ++done_jobs_;
  const std::string text = name_ + ": [" + std::to_string(done_jobs_) + "/" + std::to_string(jobs_) + "] " + line;
  if (tty_) {
    std::cerr << "\r\033[K" << text << "\n";
    draw(true);
  } else {
    std::cerr << text << "\n";
  }
}

void ProgressBar::end() {
  std::lock_guard lock(mu_);
  if (tty_ && jobs_ > 0) std::cerr << "\n";
}

void ProgressBar::draw(bool force) {
  const auto now = Clock::now();
  if (!force && now - last_draw_ < std::chrono::milliseconds(200)) return;
  last_draw_ = now;
  const double f = total_ > 0 ? static_cast<double>(done_units_) / static_cast<double>(total_) : 1.0;
  const int width = 30;
  const int filled = static_cast<int>(f * width);
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  std::cerr << "\r\033[K[" << std::string(static_cast<std::size_t>(filled), '#')
            << std::string(static_cast<std::size_t>(width - filled), '.') << "] " << done_jobs_ << "/" << jobs_
            << " " << jobs_noun_ << ", " << static_cast<int>(f * 100) << "% of " << units_noun_ << ", " << format_duration(elapsed)
            << " elapsed";
  if (f > 0.02 && f < 1) std::cerr << ", ~" << format_duration(elapsed / f - elapsed) << " left";
  std::cerr << std::flush;
}

}  // namespace verbd::cli
