// Writer: the single thread on which every write of a SqliteStore runs.
// Callers hand it a job and wait for it to finish; jobs run one at a time,
// in the order they were handed in, so writes never contend for the file
// lock among themselves and the writer-side state of the transaction in
// progress (the change counters it bumped) needs no lock. Internal to
// SqliteStore.
//
// Threading: run() may be called from any number of threads at once, but
// not from a job (it would wait for itself). The destructor finishes every
// job handed in before it returns.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>

#include "core/qual/result.h"

namespace verbd::storage {

class Writer {
 public:
  Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  ~Writer();

  // Runs `job` on the writer thread and waits for it. An exception the job
  // throws does not end the thread: it comes back as a kInternal error
  // naming it, and the writer goes on with the next job.
  Status run(const std::function<void()>& job);

 private:
  void loop();

  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>*> queue_;
  bool stopping_ = false;
  std::thread thread_;  // last: started after everything above exists
};

}  // namespace verbd::storage
