// The process tuning verbd's main() opts into (server/process_tuning.h):
// once opted in, every timestamp the process writes is still the real time —
// gettimeofday's (which the tuning replaces), SQLite's datetime('now') (which
// reads it), and spdlog's log timestamps with the daemon's pattern — each
// within a second or two of std::chrono::system_clock / clock_gettime —,
// and Box2D's profile timer reads no clock.
#include "server/process_tuning.h"

#include <box2d/box2d.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <sqlite3.h>
#include <sys/time.h>
#include <time.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <sstream>
#include <string>
#include <thread>

namespace verbd {
namespace {

double real_now() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

double system_clock_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

class ProcessTuning : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { tune_process(); }
};

TEST_F(ProcessTuning, IsOnAndIdempotent) {
  EXPECT_TRUE(process_tuned());
  tune_process();
  EXPECT_TRUE(process_tuned());
}

TEST_F(ProcessTuning, GettimeofdayIsTheRealTime) {
  for (int i = 0; i < 100; ++i) {
    const double before = real_now(), before_chrono = system_clock_now();
    timeval tv{};
    ASSERT_EQ(gettimeofday(&tv, nullptr), 0);
    const double t = static_cast<double>(tv.tv_sec) + static_cast<double>(tv.tv_usec) * 1e-6;
    const double after = real_now(), after_chrono = system_clock_now();
    // Between the reads around it (however long a preemption made that), but
    // for the coarse clock's lag of at most a tick (a few ms).
    EXPECT_GE(t, before - 0.1);
    EXPECT_LE(t, after + 0.1);
    EXPECT_GE(t, before_chrono - 0.1);
    EXPECT_LE(t, after_chrono + 0.1);
  }
}

// Box2D's profile timer reads no clock once tuned: every interval is 0 ms
// (the world's profile, which verbd never reads, is all zeros).
TEST_F(ProcessTuning, BoxTwoDsProfileTimerReadsNoClock) {
  b2Timer timer;
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(timer.GetMilliseconds(), 0.0f);
  timer.Reset();
  EXPECT_EQ(timer.GetMilliseconds(), 0.0f);
}

// And libbox2d's own timers are these: its calls reach the executable's
// b2Timer through the PLT (a Box2D linked statically or bound with
// -Bsymbolic would keep timing itself, and the saving would be lost
// silently). A world of many touching bodies stepped for a while would show
// a step time well above 0 ms if Box2D still read the clock.
TEST_F(ProcessTuning, LibBoxTwoDsWorldStepsReadNoClock) {
  b2World world(b2Vec2(0.0f, 0.0f));
  b2CircleShape circle;
  circle.m_radius = 0.25f;
  for (int i = 0; i < 400; ++i) {
    b2BodyDef def;
    def.type = b2_dynamicBody;
    def.position.Set(static_cast<float>(i % 20) * 0.45f, static_cast<float>(i / 20) * 0.45f);
    def.linearVelocity.Set(static_cast<float>(i % 7) - 3.0f, static_cast<float>(i % 5) - 2.0f);
    world.CreateBody(&def)->CreateFixture(&circle, 1.0f);
  }
  float step = 0.0f, solve = 0.0f, collide = 0.0f;
  const auto start = std::chrono::steady_clock::now();
  int steps = 0;
  for (; steps < 200 || std::chrono::steady_clock::now() - start < std::chrono::milliseconds(50); ++steps) {
    world.Step(0.015f, 8, 3);
    step += world.GetProfile().step;
    solve += world.GetProfile().solve;
    collide += world.GetProfile().collide;
  }
  EXPECT_EQ(step, 0.0f) << steps << " steps";
  EXPECT_EQ(solve, 0.0f);
  EXPECT_EQ(collide, 0.0f);
}

TEST_F(ProcessTuning, DatabaseTimestampsAreTheRealTime) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(":memory:", &db), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT (julianday('now') - 2440587.5) * 86400.0, strftime('%s', 'now')", -1,
                               &st, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  const double julian = sqlite3_column_double(st, 0);
  const double seconds = static_cast<double>(sqlite3_column_int64(st, 1));
  sqlite3_finalize(st);
  sqlite3_close(db);
  EXPECT_NEAR(julian, system_clock_now(), 2.0);
  EXPECT_NEAR(seconds, real_now(), 2.0);
}

TEST_F(ProcessTuning, LogTimestampsAreTheRealTime) {
  std::ostringstream out;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
  spdlog::logger logger("tuning-test", sink);
  // The daemon's pattern (server/json_log.cpp), UTC.
  logger.set_pattern(R"({"time":"%Y-%m-%dT%H:%M:%S.%eZ","level":"%l",%v})", spdlog::pattern_time_type::utc);
  const double before = real_now();
  logger.info(R"("msg":"x")");
  logger.flush();
  const std::string line = out.str();
  const auto at = line.find("\"time\":\"");
  ASSERT_NE(at, std::string::npos) << line;
  std::tm tm{};
  int ms = 0;
  ASSERT_EQ(std::sscanf(line.c_str() + at + 8, "%4d-%2d-%2dT%2d:%2d:%2d.%3d", &tm.tm_year, &tm.tm_mon, &tm.tm_mday,
                        &tm.tm_hour, &tm.tm_min, &tm.tm_sec, &ms),
            7)
      << line;
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  const double logged = static_cast<double>(timegm(&tm)) + ms * 1e-3;
  EXPECT_NEAR(logged, before, 2.0) << line;
}

}  // namespace
}  // namespace verbd
