// Server-Sent Events, shared by the live-recognition streams and the
// execution jobs: EventLog, a numbered and bounded buffer of events that
// readers wait on (ids from 1, for `id:` fields and Last-Event-ID
// resumption), the Last-Event-ID header parser, and write_sse, which turns a
// source of event text into a chunked text/event-stream response that ends
// when the source is finished, the server drains or the peer leaves, with a
// keep-alive comment every ~10 s of quiet.
//
// Thread-safe: an EventLog may be appended to and read from many threads.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "api/problem.h"

namespace httplib {
struct Request;
struct Response;
}  // namespace httplib

namespace verbd::api {

class EventLog {
 public:
  explicit EventLog(std::size_t max_events = 10000) : max_events_(max_events) {}

  // Appends `event` with `data` (one JSON line); returns its id. Older
  // events beyond max_events are dropped. Ignored once closed.
  std::int64_t append(const std::string& event, const nlohmann::json& data);
  // No more events: readers finish once they have read the buffered ones.
  void close();
  bool closed() const;
  std::int64_t last_id() const;

  // Waits up to `wait` for events after `*after`; returns them as SSE text
  // and advances `*after`. `finished` is set when the log is closed and
  // nothing after `*after` is left.
  std::string next(std::int64_t* after, std::chrono::milliseconds wait, bool* finished);
  // Wakes waiting readers (shutdown).
  void wake();

 private:
  const std::size_t max_events_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::pair<std::int64_t, std::string>> events_;
  std::int64_t next_id_ = 1;
  bool closed_ = false;
};

// One event as SSE text: "id: N\nevent: E\ndata: {…}\n\n".
std::string sse_text(std::int64_t id, const std::string& event, const nlohmann::json& data);

// The Last-Event-ID header (0 when absent); a 400 problem when it is not a number.
std::optional<Problem> last_event_id(const httplib::Request& req, std::int64_t* after);

// Reads the next events after `*cursor` (waiting briefly), sets `finished`
// when the source has ended.
using EventSource = std::function<std::string(std::int64_t* cursor, bool* finished)>;

// Writes a 200 text/event-stream response from `source`, starting after
// event `after`; `stop` ends it early (draining); `on_close` runs once
// when the connection ends, however it ends.
void write_sse(httplib::Response& res, std::int64_t after, EventSource source, std::function<bool()> stop,
               std::function<void()> on_close);

}  // namespace verbd::api
