// Process-wide performance settings of the verbd executable, in one place
// and opted into explicitly: main() calls tune_process() before anything
// else runs; libraries (core/ above all) never do, so a program embedding
// them keeps libc's behaviour unless it asks for this too.
//
// What tune_process() changes, for the whole process — every library and
// thread, not only the physics it is meant for:
//  - gettimeofday() reads the kernel's coarse real-time clock
//    (CLOCK_REALTIME_COARSE: the same wall clock, a few ms of resolution,
//    ~4 ns a call instead of ~27 ns). Box2D 2.4 times every world step for
//    its profile with about 12 calls, unconditionally, and that was close to
//    half of a planner's time; verbd never reads the profile. Other callers
//    are affected too: SQLite's datetime('now') and CURRENT_TIMESTAMP, and
//    anything else in the process that calls gettimeofday. They ask for
//    timestamps, not intervals, and stay right to within the coarse clock's
//    tick. verbd's own timestamps — spdlog's log lines, the store's
//    created_at/updated_at — come from std::chrono::system_clock
//    (clock_gettime) and are not affected; tests/cli/process_tuning_test.cpp
//    checks all three against the real clock after opting in.
//  - Box2D's profile timer (b2Timer, defined here: libbox2d calls it through
//    its PLT) reads no clock at all and every interval it measures is 0 ms.
//    Box2D starts and reads about a dozen per world step, only to fill
//    b2World::GetProfile(), which verbd never reads; even on the coarse
//    clock they were 15–18 % of a planner's CPU time (perf). Nothing else
//    in Box2D depends on them.
//  - glibc malloc keeps freed memory (trim threshold 256 MB, mmap threshold
//    32 MB) instead of handing it back: every planner transition builds and
//    frees a ~100 KB b2World, and with the default 128 KB threshold each
//    free at the top of a heap returned pages that the next world faulted in
//    again — with several threads also a TLB shootdown each. The cost is a
//    process that keeps up to a few hundred MB it no longer uses (the
//    daemon's idle trim, serve_command.cpp, gives it back).
// Before tune_process() the gettimeofday and b2Timer of process_tuning.cpp
// behave exactly as libc's and Box2D's.
//
// Threading: call once, at start-up, before other threads exist; calling it
// again does nothing. process_tuned() is safe from any thread.
#pragma once

namespace verbd {

void tune_process();
bool process_tuned();

}  // namespace verbd
