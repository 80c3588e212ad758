// release_free_heap(): gives the pages of freed heap memory back to the
// operating system (glibc malloc_trim; a no-op elsewhere).
//
// Why: a job's planner tree (tens of MiB of small nodes, all freed when the
// job ends) otherwise stays resident in its worker thread's malloc arena:
// free() gives back only the arena's top, and one live block above the freed
// nodes keeps even that. Calling this after each job keeps the daemon's
// resident size near the heap it uses.
//
// Thread-safe (malloc_trim locks each arena in turn, so threads allocating
// in it wait meanwhile). Its cost follows what it gives back: ~5 ms after
// 64 MiB were freed, microseconds when little was; so call it after work
// that freed much, not per request. No errors.
#pragma once

namespace verbd::jobs {

void release_free_heap() noexcept;

}  // namespace verbd::jobs
