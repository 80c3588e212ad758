// Writer: the single thread on which every write of a SqliteStore runs.
// Callers hand it a job and wait for it to finish; jobs run one at a time,
// in the order they were handed in, so writes never contend for the file
// lock among themselves and the writer-side state of the transaction in
// progress needs no lock. Internal to SqliteStore.
//
// Batches (group commit): the loop takes every job queued when it wakes (up
// to `max_batch`) as one batch, runs each job's run() in turn, then ends the
// batch once (`end_batch`: the store's COMMIT, one fsync for all of them),
// then calls each job's finish() with how the batch ended, in order. A
// caller is woken only after its finish(): an acknowledged write is
// committed and on disk, as with one transaction per write, but a batch of
// N concurrent writes pays one fsync instead of N. A job handed in through
// run_alone() forms a batch of its own that is not ended (a checkpoint,
// which must run outside any transaction).
//
// Threading: run() and run_alone() may be called from any number of threads
// at once, but not from a job (it would wait for itself). The destructor
// finishes every job handed in before it returns. An exception from a job
// (or from end_batch) never ends the thread.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>

#include "core/qual/result.h"

namespace verbd::storage {

class Writer {
 public:
  // A write in two phases, both on the writer thread: `run` inside the
  // batch, `finish` after the batch ended, with the Status end_batch
  // returned. `finish` may be empty.
  struct Job {
    std::function<void()> run;
    std::function<void(const Status& ended)> finish;
  };
  // Ends a batch (after its last run()) and says how it ended; empty: a
  // batch needs no ending.
  using EndBatch = std::function<Status()>;

  static constexpr std::size_t kDefaultMaxBatch = 256;

  explicit Writer(EndBatch end_batch = nullptr, std::size_t max_batch = kDefaultMaxBatch);
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  ~Writer();

  // Runs `job` in the next batch and waits for its finish(). An exception
  // either phase throws comes back as a kInternal error naming it (after
  // finish still ran), and the writer goes on.
  Status run(const Job& job);
  // Runs `job` in a batch of its own, outside any transaction, and waits.
  Status run_alone(const std::function<void()>& job);

  // Batches ended so far (a test hook: fewer than writes when they grouped).
  std::uint64_t batches() const { return batches_.load(std::memory_order_acquire); }
  // Jobs handed in and not yet taken into a batch (a test hook).
  std::size_t queued() {
    std::lock_guard lock(mu_);
    return queue_.size();
  }

 private:
  struct Queued;
  void loop();
  void run_batch(std::deque<Queued*>& batch);
  // Queues `q` and waits until its batch finished it.
  Status wait_for(Queued& q);

  EndBatch end_batch_;
  std::size_t max_batch_;
  std::atomic<std::uint64_t> batches_{0};
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Queued*> queue_;
  bool stopping_ = false;
  // The batch being run: the writer thread's alone (a member, not a local of
  // loop(): LeakSanitizer then finds its memory through this object even in
  // a thread that started while a check ran, see docs/results.md).
  std::deque<Queued*> batch_;
  std::thread thread_;  // last: started after everything above exists
};

}  // namespace verbd::storage
