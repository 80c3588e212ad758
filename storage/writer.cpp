#include "storage/writer.h"

#include <string>

namespace verbd::storage {

// A job handed in and the caller waiting for it.
struct Writer::Queued {
  const Job* job;
  bool alone = false;
  std::string thrown;  // what() of an exception a phase threw; empty: none
  bool done = false;
  std::mutex done_mu;
  std::condition_variable done_cv;
};

namespace {

// Runs `f`, turning an exception into its description in `thrown`.
template <typename F>
void guarded(F&& f, std::string& thrown) {
  try {
    f();
  } catch (const std::exception& e) {
    if (thrown.empty()) thrown = std::string("a write threw: ") + e.what();
  } catch (...) {
    if (thrown.empty()) thrown = "a write threw an unknown exception";
  }
}

}  // namespace

Writer::Writer(EndBatch end_batch, std::size_t max_batch)
    : end_batch_(std::move(end_batch)), max_batch_(max_batch == 0 ? 1 : max_batch), thread_([this] { loop(); }) {}

Writer::~Writer() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void Writer::loop() {
  std::deque<Queued*>& batch = batch_;
  for (;;) {
    {
      std::unique_lock lock(mu_);
      cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and every queued write is done
      // A job run alone takes a batch of its own; the batch before it ends
      // before it runs.
      if (queue_.front()->alone) {
        batch.push_back(queue_.front());
        queue_.pop_front();
      } else {
        while (!queue_.empty() && !queue_.front()->alone && batch.size() < max_batch_) {
          batch.push_back(queue_.front());
          queue_.pop_front();
        }
      }
    }
    run_batch(batch);
    batch.clear();
  }
}

void Writer::run_batch(std::deque<Queued*>& batch) {
  for (Queued* q : batch) guarded([&] { q->job->run(); }, q->thrown);
  Status ended = Status::Ok();
  if (!batch.front()->alone) {
    if (end_batch_) {
      std::string thrown;
      guarded([&] { ended = end_batch_(); }, thrown);
      if (!thrown.empty()) ended = Error{ErrorCode::kInternal, "ending a batch: " + thrown, ""};
    }
    batches_.fetch_add(1, std::memory_order_acq_rel);
  }
  for (Queued* q : batch) {
    if (q->job->finish) guarded([&] { q->job->finish(ended); }, q->thrown);
    std::lock_guard lock(q->done_mu);
    q->done = true;
    q->done_cv.notify_one();  // q may be gone once done_mu is released
  }
}

Status Writer::wait_for(Queued& q) {
  {
    std::lock_guard lock(mu_);
    queue_.push_back(&q);
  }
  cv_.notify_one();
  std::unique_lock lock(q.done_mu);
  q.done_cv.wait(lock, [&] { return q.done; });
  if (!q.thrown.empty()) return Error{ErrorCode::kInternal, q.thrown, ""};
  return Status::Ok();
}

Status Writer::run(const Job& job) {
  Queued q;
  q.job = &job;
  return wait_for(q);
}

Status Writer::run_alone(const std::function<void()>& job) {
  const Job alone{job, nullptr};
  Queued q;
  q.job = &alone;
  q.alone = true;
  return wait_for(q);
}

}  // namespace verbd::storage
