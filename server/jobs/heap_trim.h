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
//
// A no-op in a sanitizer build (VERBD_SANITIZER_ALLOCATOR): the sanitizer's
// allocator stands in for glibc malloc, so glibc's arenas hold nothing, and
// glibc's malloc is never initialized by a malloc. malloc_trim then
// initializes it, and gives the calling thread the main arena without
// counting it as attached. Two worker threads that trimmed first at the same
// moment both held it, and the second to exit failed glibc's assertion
// "a->attached_threads > 0" and aborted the process (once, in an ASan run of
// the jobs tests).
#pragma once

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define VERBD_SANITIZER_ALLOCATOR 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define VERBD_SANITIZER_ALLOCATOR 1
#endif

namespace verbd::jobs {

void release_free_heap() noexcept;

}  // namespace verbd::jobs
