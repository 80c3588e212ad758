// The writer thread survives a job that throws (issue #17, finding 1: an
// exception in the writer used to end the process).
#include "storage/writer.h"

#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace verbd::storage {
namespace {

TEST(Writer, AJobThatThrowsIsAnErrorAndTheWriterGoesOn) {
  Writer w;
  int ran = 0;
  EXPECT_TRUE(w.run({[&] { ++ran; }, nullptr}).ok());
  const auto failed = w.run({[] { throw std::runtime_error("boom"); }, nullptr});
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.error().code, ErrorCode::kInternal);
  EXPECT_NE(failed.error().message.find("boom"), std::string::npos);
  EXPECT_FALSE(w.run({[] { throw 42; }, nullptr}).ok());
  EXPECT_FALSE(w.run({[&] { ++ran; }, [](const Status&) { throw 42; }}).ok());
  EXPECT_FALSE(w.run_alone([] { throw 42; }).ok());
  EXPECT_TRUE(w.run_alone([&] { ++ran; }).ok());
  EXPECT_TRUE(w.run({[&] { ++ran; }, nullptr}).ok());
  EXPECT_EQ(ran, 4);
}

// Jobs queued while the writer is busy run as one batch: each run() in
// order, then one end_batch, then each finish() with its Status — and a
// caller returns only after its finish.
TEST(Writer, JobsQueuedWhileBusyRunAsOneBatchEndedOnce) {
  std::mutex mu;
  std::vector<std::string> log;
  auto note = [&](const std::string& what) {
    std::lock_guard lock(mu);
    log.push_back(what);
  };
  int ends = 0;
  Writer w([&] {
    ++ends;
    note("end");
    return ends == 2 ? Status(Error{ErrorCode::kUnavailable, "commit failed", ""}) : Status::Ok();
  });

  // The first job holds the writer until the others are queued.
  std::mutex gate_mu;
  std::condition_variable gate_cv;
  bool open = false;
  std::thread first([&] {
    EXPECT_TRUE(w.run({[&] {
                         note("run first");
                         std::unique_lock lock(gate_mu);
                         gate_cv.wait(lock, [&] { return open; });
                       },
                       nullptr})
                    .ok());
  });
  for (bool running = false; !running; std::this_thread::yield()) {
    std::lock_guard lock(mu);
    running = !log.empty();
  }
  constexpr int kOthers = 5;
  std::vector<Status> ended(kOthers, Status::Ok());
  std::vector<std::thread> others;
  for (int i = 0; i < kOthers; ++i) {
    others.emplace_back([&, i] {
      EXPECT_TRUE(w.run({[&] { note("run"); }, [&, i](const Status& s) {
                           ended[i] = s;
                           note("finish");
                         }})
                      .ok());
    });
  }
  while (w.queued() < kOthers) std::this_thread::yield();
  {
    std::lock_guard lock(gate_mu);
    open = true;
  }
  gate_cv.notify_all();
  first.join();
  for (auto& t : others) t.join();

  // Every batch is run…, end, finish…; the first one holds only the first job.
  ASSERT_EQ(log.size(), 2u + 2u * kOthers + 1u);
  EXPECT_EQ(log[0], "run first");
  EXPECT_EQ(log[1], "end");
  EXPECT_EQ(w.batches(), static_cast<std::uint64_t>(ends));
  EXPECT_EQ(ends, 2) << "the queued jobs did not group";
  std::size_t i = 2;
  while (i < log.size()) {
    std::size_t runs = 0;
    while (i < log.size() && log[i] == "run") ++runs, ++i;
    ASSERT_LT(i, log.size());
    EXPECT_EQ(log[i], "end");
    ++i;
    for (std::size_t k = 0; k < runs; ++k, ++i) {
      ASSERT_LT(i, log.size());
      EXPECT_EQ(log[i], "finish");
    }
  }
  // The second batch's end failed: its jobs were told so.
  int failed = 0;
  for (const auto& s : ended) failed += s.ok() ? 0 : 1;
  EXPECT_EQ(failed, kOthers);
}

}  // namespace
}  // namespace verbd::storage
