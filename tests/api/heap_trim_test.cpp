// release_free_heap() (server/jobs/heap_trim.h): freed heap memory of a
// thread's arena, pinned below a live block, leaves the resident set.
#include "server/jobs/heap_trim.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

namespace {

// RssAnon of this process in KiB (0 when /proc is not there).
long rss_anon_kib() {
  std::ifstream in("/proc/self/status");
  std::string key;
  long value = 0;
  while (in >> key) {
    if (key == "RssAnon:") {
      in >> value;
      return value;
    }
    in.ignore(1 << 12, '\n');
  }
  return 0;
}

TEST(HeapTrim, FreedSmallBlocksOfAWorkerThreadLeaveTheResidentSet) {
#if !defined(__GLIBC__)
  GTEST_SKIP() << "malloc_trim is glibc's";
#endif
#if defined(VERBD_SANITIZER_ALLOCATOR)
  GTEST_SKIP() << "a sanitizer's allocator stands in for glibc malloc, whose arenas malloc_trim trims";
#endif
  if (rss_anon_kib() == 0) GTEST_SKIP() << "no /proc/self/status";
  long before = 0, after = 0;
  void* pin = nullptr;
  // As a job does: many small nodes from a worker thread, all freed but one
  // allocated last, which keeps the arena's top from being trimmed on free.
  std::thread worker([&] {
    constexpr std::size_t kBlock = 256, kBlocks = (std::size_t{64} << 20) / kBlock;
    std::vector<void*> blocks(kBlocks);
    for (auto& b : blocks) {
      b = std::malloc(kBlock);
      std::memset(b, 1, kBlock);
    }
    pin = std::malloc(kBlock);
    std::memset(pin, 1, kBlock);
    for (auto* b : blocks) std::free(b);
    before = rss_anon_kib();
    verbd::jobs::release_free_heap();
    after = rss_anon_kib();
  });
  worker.join();
  std::free(pin);
  // 64 MiB were freed; at least half of it must leave.
  EXPECT_LT(after, before - 32 * 1024) << "RssAnon before " << before << " KiB, after " << after << " KiB";
}

}  // namespace
