#include "api/sse.h"

#include <httplib.h>

#include <memory>

#include "api/input.h"

namespace verbd::api {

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
