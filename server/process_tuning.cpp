#include "server/process_tuning.h"

#include <box2d/b2_timer.h>
#include <malloc.h>
#include <sys/time.h>
#include <time.h>

#include <atomic>

namespace verbd {
namespace {

std::atomic<bool> coarse_clock{false};

}  // namespace

void tune_process() {
  if (coarse_clock.load()) return;
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  coarse_clock.store(true);
}

bool process_tuned() { return coarse_clock.load(); }

}  // namespace verbd

// Defined in the executable, this gettimeofday is the one the dynamic linker
// binds every caller to (libbox2d's, libsqlite3's, libc's own users'): this
// object file is linked only into programs that call tune_process(). Until
// they do, it reads the precise real-time clock, as libc's does.
extern "C" int gettimeofday(struct timeval* tv, void* tz) noexcept {
  timespec ts{};
  clock_gettime(verbd::coarse_clock.load(std::memory_order_relaxed) ? CLOCK_REALTIME_COARSE : CLOCK_REALTIME, &ts);
  tv->tv_sec = ts.tv_sec;  // glibc declares tv nonnull
  tv->tv_usec = static_cast<suseconds_t>(ts.tv_nsec / 1000);
  if (tz != nullptr) {  // obsolete; glibc reports UTC with no DST
    auto* zone = static_cast<struct timezone*>(tz);
    zone->tz_minuteswest = 0;
    zone->tz_dsttime = 0;
  }
  return 0;
}

// Box2D's profile timer, defined in the executable for the same reason:
// libbox2d calls b2Timer through its PLT, so these are the ones it runs.
// Once tuned the timer reads no clock and every interval is 0 ms (Box2D only
// fills b2World's profile with them, which verbd never reads; Box2D 2.4.1
// starts and reads about a dozen timers per world step). Until then it times
// as Box2D's own does, with gettimeofday.
b2Timer::b2Timer() { Reset(); }

void b2Timer::Reset() {
  if (verbd::coarse_clock.load(std::memory_order_relaxed)) {
    m_start_sec = m_start_usec = 0;
    return;
  }
  timeval t{};
  gettimeofday(&t, nullptr);
  m_start_sec = static_cast<unsigned long long>(t.tv_sec);
  m_start_usec = static_cast<unsigned long long>(t.tv_usec);
}

float b2Timer::GetMilliseconds() const {
  if (verbd::coarse_clock.load(std::memory_order_relaxed)) return 0.0f;
  timeval t{};
  gettimeofday(&t, nullptr);
  const double ms = (static_cast<double>(t.tv_sec) - static_cast<double>(m_start_sec)) * 1000.0 +
                    (static_cast<double>(t.tv_usec) - static_cast<double>(m_start_usec)) / 1000.0;
  return static_cast<float>(ms);
}
