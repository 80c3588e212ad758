#include "server/jobs/event_log.h"

namespace verbd::jobs {

std::string sse_text(std::int64_t id, const std::string& event, const nlohmann::json& data) {
  return "id: " + std::to_string(id) + "\nevent: " + event + "\ndata: " +
         data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n\n";
}

std::int64_t EventLog::append(const std::string& event, const nlohmann::json& data) {
  std::lock_guard lock(mu_);
  if (closed_) return next_id_ - 1;
  const std::int64_t id = next_id_++;
  events_.emplace_back(id, sse_text(id, event, data));
  bytes_ += events_.back().second.size();
  if (events_.size() > max_events_) {
    bytes_ -= events_.front().second.size();
    events_.pop_front();
  }
  cv_.notify_all();
  return id;
}

void EventLog::close() {
  std::lock_guard lock(mu_);
  closed_ = true;
  cv_.notify_all();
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

std::size_t EventLog::bytes() const {
  std::lock_guard lock(mu_);
  return bytes_;
}

void EventLog::wake() {
  std::lock_guard lock(mu_);
  cv_.notify_all();
}

}  // namespace verbd::jobs
