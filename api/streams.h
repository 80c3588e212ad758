// Streams: the registry of live-recognition streams (POST /v1/streams, …/states,
// …/events as Server-Sent Events).
//
// Streams live in memory: they do not survive a restart. A stream keeps the
// recognition snapshot it was created with (its machines stay valid while it
// lives), one StreamingRecognizer per (verb, binding) and a bounded EventLog
// of its events, numbered from 1 for SSE `id:` fields and Last-Event-ID
// resumption. Without a full binding, recognizers are added as new objects
// appear in the states, starting at the step where the object first
// appeared. Idle streams (no states posted, no event connection) expire.
//
// Events: "started", "progress", "accepted", "violated" (core/recognize/
// recognizer.h), and "rejected" — an acceptance the contact rule (core/
// recognize/contact_rule.h) refuses. A stream cannot see the future, so it
// judges the recognizer's states so far (from its first state to the
// acceptance): an acceptance is rejected when a contact over the verb's roles
// that no training demonstration held appeared in them and did not hold at
// every one of them (the scene); its "contact" names it. A contact made after
// an acceptance does not take it back. Among rival assignments of the same
// objects only the best fitting report each event (core/recognize/
// attribution.h).
//
// Thread-safe: every public method may be called from many threads.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/problem.h"
#include "api/recognition_models.h"
#include "core/qual/result.h"

namespace verbd::api {

struct StreamOptions {
  std::chrono::milliseconds idle_timeout{std::chrono::minutes(10)};
  int max_event_connections = 8;
  std::size_t max_streams = 1000;
  std::size_t max_buffered_events = 10000;  // per stream; older ones are dropped
  // Per-client shares, so that one API key (or, without keys, one remote
  // address) cannot take every slot: event connections (streams' and
  // executions') and open streams one client may hold.
  int max_event_connections_per_client = 4;
  std::size_t max_streams_per_client = 500;
  // (verb, binding) recognizers of one stream, and of all open streams (each
  // holds its machines' state until the stream closes).
  std::size_t max_recognizers = 1000;
  std::size_t max_total_recognizers = 10000;
  // The bytes the recognizers of all open streams hold together (a
  // recognizer's state grows with its verb's machines: a few words per node).
  std::size_t max_total_recognizer_bytes = std::size_t{1} << 30;
  // The work one batch of states may cost (push()): the server's
  // --max-recognition-work, as for POST /v1/recognize.
  std::size_t max_batch_work = 200'000'000;
};

// What the recognizers of the open streams hold together; shared with each
// stream, which may outlive the registry on an event connection.
struct StreamTotals {
  std::mutex mu;
  std::size_t recognizers = 0, bytes = 0;
};

// Whether an event connection may open: yes, no because every connection is
// taken, or no because this client holds its share.
enum class Admission { kAdmitted, kAllTaken, kClientShareTaken };

class Streams {
 public:
  explicit Streams(StreamOptions options) : options_(options) {}
  Streams(const Streams&) = delete;
  Streams& operator=(const Streams&) = delete;

  // Creates a stream held by `client` (see Call::client); its description
  // {"id","verbs","binding","steps","recognizers","idle_timeout_seconds",
  // "states_url","events_url"}. Errors: kUnavailable past max_streams, and
  // kUnavailable at "client" when `client` holds max_streams_per_client;
  // kInvalid at binding when the binding search is too large.
  Result<nlohmann::json> create(std::shared_ptr<const RecognitionSnapshot> snap, RecognitionTarget target,
                                const std::string& client);
  // Feeds states (each the proposition names true at one step); the events
  // they caused. kNotFound at id for an unknown, closed or expired stream;
  // kInvalid at binding when new objects would need too many bindings; when
  // the batch's work (its recognizers, those it adds included, x each
  // state's propositions and the recognizers' step work) would pass
  // max_batch_work, an error whose Problem, a 422 too-much-work at states,
  // is in *refused (when not null). Either way the stream is left as it was.
  Result<nlohmann::json> push(const std::string& id, const std::vector<std::vector<std::string>>& states,
                              std::optional<Problem>* refused);
  // {"id","verbs","binding","steps","recognizers","last_event_id",
  //  "event_connections","idle_timeout_seconds"}; kNotFound as push().
  Result<nlohmann::json> describe(const std::string& id);
  // False when no such stream was open.
  bool close(const std::string& id);

  // Event connections of `client`: refused when max_event_connections are
  // open, or when the client holds max_event_connections_per_client. Each
  // admitted one is released once, with the same client.
  Admission acquire_connection(const std::string& client);
  void release_connection(const std::string& client);

  struct Stream;
  // An event connection on a live stream (kNotFound at id when unknown,
  // closed or expired); it keeps the stream from expiring until end_events().
  Result<std::shared_ptr<Stream>> begin_events(const std::string& id);
  void end_events(Stream& s);
  // Waits up to `wait` for events after `*after`; returns them as SSE text
  // and advances `*after`. `finished` is set when the stream is closed and
  // every buffered event after `*after` has been returned.
  std::string next_events(Stream& s, std::int64_t* after, std::chrono::milliseconds wait, bool* finished);

  const StreamOptions& options() const { return options_; }

 private:
  std::shared_ptr<Stream> find(const std::string& id);  // live streams only; expires idle ones
  void expire_locked(std::chrono::steady_clock::time_point now);

  StreamOptions options_;
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<Stream>> streams_;
  int connections_ = 0;
  // Per client (only clients holding some): open event connections, open streams.
  std::map<std::string, int> client_connections_;
  std::map<std::string, std::size_t> client_streams_;
  void forget_stream_locked(const Stream& s);
  std::shared_ptr<StreamTotals> totals_ = std::make_shared<StreamTotals>();
};

}  // namespace verbd::api
