#include "storage/writer.h"

namespace verbd::storage {

Writer::Writer() : thread_([this] { loop(); }) {}

Writer::~Writer() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void Writer::loop() {
  for (;;) {
    std::function<void()>* job = nullptr;
    {
      std::unique_lock lock(mu_);
      cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and every queued write is done
      job = queue_.front();
      queue_.pop_front();
    }
    (*job)();
  }
}

Status Writer::run(const std::function<void()>& job) {
  std::mutex done_mu;
  std::condition_variable done_cv;
  bool done = false;
  std::string thrown;  // what() of an exception the job threw; empty: none
  std::function<void()> wrapped = [&] {
    try {
      job();
    } catch (const std::exception& e) {
      thrown = std::string("a write threw: ") + e.what();
    } catch (...) {
      thrown = "a write threw an unknown exception";
    }
    std::lock_guard lock(done_mu);
    done = true;
    done_cv.notify_one();
  };
  {
    std::lock_guard lock(mu_);
    queue_.push_back(&wrapped);
  }
  cv_.notify_one();
  std::unique_lock lock(done_mu);
  done_cv.wait(lock, [&] { return done; });
  if (!thrown.empty()) return Error{ErrorCode::kInternal, thrown, ""};
  return Status::Ok();
}

}  // namespace verbd::storage
