// Recognition in the daemon: if and when a verb happened in a trace, and
// which objects did it (POST /v1/recognize), and live recognition over
// streams of states (POST /v1/streams, …/states, …/events as SSE).
//
// Recognizers keeps an immutable snapshot of every verb's stored Verb FSMs
// ("vfsm-positive", "vfsm-negative"), rebuilt only when the store's
// generation changes, like the Classifier. Queries are lifted under each
// candidate binding by looking propositions up in the snapshot's symbol
// table (a proposition the table lacks is in no edge label, so dropping it
// changes nothing), so a snapshot is never written after it is built.
//
// Streams live in memory: they do not survive a restart. A stream keeps the
// snapshot it was created with (its machines stay valid while it lives),
// one StreamingRecognizer per (verb, binding) and a bounded buffer of its
// events, numbered from 1 for SSE `id:` fields and Last-Event-ID resumption.
// Without a full binding, recognizers are added as new objects appear in the
// states, starting at the step where the object first appeared. Idle
// streams (no states posted, no event connection) expire.
//
// Who did it: when several assignments of the same objects to a verb's
// roles find the same occurrence (or violation, or event) — a machine made
// of contacts cannot tell go's agent from its place, a contact holds both
// ways — only the assignments that fit the demonstrations best are
// reported: the fewest propositions over the roles that the demonstrations
// never held (InFrontOf(place,agent): a place never faces anything).
//
// Thread-safe: every public method may be called from many threads.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/problem.h"
#include "api/snapshot_cache.h"
#include "core/learn/vfsm.h"
#include "core/qual/proposition.h"
#include "core/qual/symbol_table.h"
#include "storage/store.h"

namespace verbd::api {

struct VerbMachines {
  std::string verb;
  std::vector<std::string> roles;
  Vfsm positive;
  Vfsm negative;
  std::int64_t positive_version = 0;
  std::int64_t negative_version = 0;
  // The lifted propositions the positive machine's demonstrations held (its
  // stage stats) or its labels name; empty for a machine without stage
  // stats (then every binding fits equally).
  std::set<std::string> seen;
  // Whether a lifted proposition name is over this verb's roles alone and
  // was never seen; summed over a trace's names under one binding, the
  // misfit of that assignment of roles to objects.
  bool unseen(const std::string& lifted) const;
};

struct RecognitionSnapshot {
  std::uint64_t generation = 0;
  SymbolTable symbols;
  std::map<std::string, VerbMachines> verbs;  // verbs with a positive machine
};

// A request's verbs and (partial) binding, checked against a snapshot.
struct RecognitionTarget {
  std::vector<const VerbMachines*> verbs;
  RoleBinding binding;  // role → object, any subset of the verbs' roles
};

// The most (verb, binding) pairs one request or stream may search.
constexpr std::size_t kMaxBindings = 5000;

class Recognizers {
 public:
  explicit Recognizers(storage::Store& store) : store_(store) {}

  // The current snapshot, or null with a 503 problem.
  std::shared_ptr<const RecognitionSnapshot> snapshot(Problem* problem);

  // Resolves `verbs` (empty: every verb with a VFSM) and checks the binding's
  // roles. Problems: 404 naming verbs[i] (unknown verb), 409 when a verb
  // asked for has no model, 422 naming binding.<role>.
  std::optional<RecognitionTarget> target(const RecognitionSnapshot& snap, const std::vector<std::string>& verbs,
                                          const RoleBinding& binding, Problem* problem);

  // Offline recognition of a trace (named fluents, not lifted):
  // {"occurrences":[{"verb","binding","start","end"}],"violations":[{"verb","binding","start","step"}],
  //  "bindings_searched"}. Problems: 422 naming binding.<role> for an object
  // not in the trace, 422 naming binding when the search would be too large.
  std::optional<nlohmann::json> recognize(const RecognitionSnapshot& snap, const RecognitionTarget& target,
                                          const storage::RelationalTrace& trace, Problem* problem);

 private:
  std::shared_ptr<const RecognitionSnapshot> build_snapshot(Problem* problem);

  storage::Store& store_;
  SnapshotCache<RecognitionSnapshot> cache_;
};

struct StreamOptions {
  std::chrono::milliseconds idle_timeout{std::chrono::minutes(10)};
  int max_event_connections = 8;
  std::size_t max_streams = 1000;
  std::size_t max_buffered_events = 10000;  // per stream; older ones are dropped
};

class Streams {
 public:
  explicit Streams(StreamOptions options) : options_(options) {}

  // Creates a stream; its description {"id","verbs","binding","created_at_step"...}.
  // Problems: 503 past max_streams.
  std::optional<nlohmann::json> create(std::shared_ptr<const RecognitionSnapshot> snap, RecognitionTarget target,
                                       Problem* problem);
  // Feeds states (each the proposition names true at one step); the events
  // they caused. 404 for an unknown, closed or expired stream; 422 naming
  // binding when new objects would need too many bindings.
  std::optional<nlohmann::json> push(const std::string& id, const std::vector<std::vector<std::string>>& states,
                                     Problem* problem);
  std::optional<nlohmann::json> describe(const std::string& id, Problem* problem);
  bool close(const std::string& id);

  // Event connections: acquire() fails when max_event_connections are open.
  bool acquire_connection();
  void release_connection();
  int open_connections() const;

  // next_events waits up to `wait` for events after `after`; returns them as
  // SSE text and advances `after`. `finished` is set when the stream is
  // closed and every buffered event after `after` has been returned.
  struct Stream;
  // An event connection on a live stream (null with a 404 problem when
  // unknown, closed or expired); it keeps the stream from expiring until
  // end_events().
  std::shared_ptr<Stream> begin_events(const std::string& id, Problem* problem);
  void end_events(Stream& s);
  std::string next_events(Stream& s, std::int64_t* after, std::chrono::milliseconds wait, bool* finished);
  // Wakes every waiting event connection (shutdown).
  void wake_all();

  const StreamOptions& options() const { return options_; }

 private:
  std::shared_ptr<Stream> find(const std::string& id);  // live streams only; expires idle ones
  void expire_locked(std::chrono::steady_clock::time_point now);

  StreamOptions options_;
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<Stream>> streams_;
  int connections_ = 0;
};

}  // namespace verbd::api
