#include "api/sse.h"

#include <httplib.h>

#include <memory>

#include "api/input.h"

namespace verbd::api {

std::string sse_text(std::int64_t id, const std::string& event, const nlohmann::json& data) {
  return "id: " + std::to_string(id) + "\nevent: " + event + "\ndata: " + input::dump(data) + "\n\n";
}

std::int64_t EventLog::append(const std::string& event, const nlohmann::json& data) {
  std::lock_guard lock(mu_);
  if (closed_) return next_id_ - 1;
  const std::int64_t id = next_id_++;
  events_.emplace_back(id, sse_text(id, event, data));
  if (events_.size() > max_events_) events_.pop_front();
  cv_.notify_all();
  return id;
}

void EventLog::close() {
  std::lock_guard lock(mu_);
  closed_ = true;
  cv_.notify_all();
}

bool EventLog::closed() const {
  std::lock_guard lock(mu_);
  return closed_;
}

std::int64_t EventLog::last_id() const {
  std::lock_guard lock(mu_);
  return next_id_ - 1;
}

std::string EventLog::next(std::int64_t* after, std::chrono::milliseconds wait, bool* finished) {
  std::unique_lock lock(mu_);
  auto pending = [&] { return closed_ || (!events_.empty() && events_.back().first > *after); };
  if (!pending()) cv_.wait_for(lock, wait, pending);
  std::string text;
  for (const auto& [id, t] : events_) {
    if (id <= *after) continue;
    text += t;
    *after = id;
  }
  *finished = closed_;
  return text;
}

void EventLog::wake() {
  std::lock_guard lock(mu_);
  cv_.notify_all();
}

std::optional<Problem> last_event_id(const httplib::Request& req, std::int64_t* after) {
  *after = 0;
  if (!req.has_header("Last-Event-ID")) return std::nullopt;
  auto id = input::parse_id(req.get_header_value("Last-Event-ID"));
  if (!id) return Problem::bad_request("Last-Event-ID must be an event id (a number)", "Last-Event-ID");
  *after = *id;
  return std::nullopt;
}

void write_sse(httplib::Response& res, std::int64_t after, EventSource source, std::function<bool()> stop,
               std::function<void()> on_close) {
  res.status = 200;
  res.set_header("Cache-Control", "no-cache");
  auto cursor = std::make_shared<std::int64_t>(after);
  auto quiet = std::make_shared<int>(0);
  res.set_chunked_content_provider(
      "text/event-stream",
      [source = std::move(source), stop, cursor, quiet](std::size_t, httplib::DataSink& sink) {
        if (stop() || !sink.is_writable()) {
          sink.done();
          return true;
        }
        bool finished = false;
        const std::string text = source(cursor.get(), &finished);
        if (!text.empty()) {
          *quiet = 0;
          if (!sink.write(text.data(), text.size())) return false;
        } else if (++*quiet >= 20) {  // a comment every ~10 s keeps proxies and dead-peer checks going
          *quiet = 0;
          static const char kKeepAlive[] = ": keep-alive\n\n";
          if (!sink.write(kKeepAlive, sizeof kKeepAlive - 1)) return false;
        }
        if (finished || stop()) sink.done();
        return true;
      },
      [on_close = std::move(on_close)](bool) { on_close(); });
}

}  // namespace verbd::api
