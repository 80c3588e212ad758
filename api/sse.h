// Server-Sent Events over HTTP, shared by the live-recognition streams and
// the execution jobs, whose events are kept in an EventLog
// (server/jobs/event_log.h, named here as api::EventLog): the Last-Event-ID
// header parser, and write_sse, which turns a source of event text into a
// chunked text/event-stream response that ends when the source is
// finished, the server drains or the peer leaves, with a keep-alive comment
// every ~10 s of quiet.
//
// Thread-safe: the functions keep no state of their own.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "api/problem.h"
#include "server/jobs/event_log.h"

namespace httplib {
struct Request;
struct Response;
}  // namespace httplib

namespace verbd::api {

using jobs::EventLog;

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
