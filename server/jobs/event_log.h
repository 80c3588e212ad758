// EventLog: the numbered, bounded buffer of one execution job's events that
// HTTP readers wait on. Each event is kept as its Server-Sent Events text
// ("id: N\nevent: E\ndata: {…}\n\n"), ids from 1, so that a reader resumes
// after a Last-Event-ID by skipping what it has seen. The log knows nothing
// of HTTP: api/sse.h writes its text to a response.
//
// Ownership and threading: shared (std::shared_ptr) between the job runner
// that appends and the readers; every method is thread-safe. Appending never
// fails; once closed, appends are ignored. bytes() is what the buffered
// events hold, for the owner's memory bounds.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

namespace verbd::jobs {

class EventLog {
 public:
  explicit EventLog(std::size_t max_events = 10000) : max_events_(max_events) {}

  // Appends `event` with `data` (one JSON line); returns its id. Older
  // events beyond max_events are dropped. Ignored once closed.
  std::int64_t append(const std::string& event, const nlohmann::json& data);
  // No more events: readers finish once they have read the buffered ones.
  void close();

  // Waits up to `wait` for events after `*after`; returns them as SSE text
  // and advances `*after`. `finished` is set when the log is closed and
  // nothing after `*after` is left.
  std::string next(std::int64_t* after, std::chrono::milliseconds wait, bool* finished);
  // Wakes waiting readers (shutdown).
  void wake();
  // The bytes of the buffered events' text.
  std::size_t bytes() const;

 private:
  const std::size_t max_events_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::pair<std::int64_t, std::string>> events_;
  std::size_t bytes_ = 0;
  std::int64_t next_id_ = 1;
  bool closed_ = false;
};

// One event as SSE text: "id: N\nevent: E\ndata: {…}\n\n" (invalid UTF-8 in
// the data replaced, never thrown).
std::string sse_text(std::int64_t id, const std::string& event, const nlohmann::json& data);

}  // namespace verbd::jobs
