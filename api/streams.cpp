#include "api/streams.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <optional>
#include <random>
#include <set>
#include <tuple>
#include <unordered_map>

#include "api/input.h"
#include "api/limits.h"
#include "api/ids.h"
#include "api/sse.h"
#include "core/recognize/recognizer.h"

namespace verbd::api {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string binding_key(const std::string& verb, const RoleBinding& b) {
  std::string k = verb;
  for (const auto& [role, object] : b) k += '\n' + role + '=' + object;
  return k;
}

Error no_stream(const std::string& id) {
  return Error{ErrorCode::kNotFound, "no open stream '" + id + "' (unknown, closed, or expired after being idle)",
               "id"};
}

}  // namespace

struct Streams::Stream {
  // One recognizer: a verb under one full binding, from stream step `offset`.
  struct Rec {
    // What a proposition name of the stream is under this binding.
    struct Name {
      std::optional<PropId> id;  // in the snapshot's table; none: in no label
      int contact = -1;          // index in `contacts` when a forbidden contact
    };
    const VerbMachines* vm = nullptr;
    RoleBinding binding;
    std::int64_t offset = 0;  // the stream step of the recognizer's first state
    StreamingRecognizer recognizer;
    std::unordered_map<std::string, Name> names;
    std::size_t misfit = 0;  // the unseen propositions of `names` (RoleFit::unseen)
    // The forbidden contacts (ContactRule::forbidden) held so far, by lifted
    // name: the trace name first seen for it and the states that held it.
    std::map<std::string, int> contact_index;
    std::vector<std::string> contact_names;
    std::vector<std::int64_t> held, last_counted;
    std::int64_t states = 0;  // states fed to the recognizer

    Rec(const VerbMachines* m, RoleBinding b, std::int64_t off)
        : vm(m), binding(std::move(b)), offset(off),
          recognizer(m->program, &m->positive, m->negative_or_null()) {}

    // The ids of a state's names under the binding; counts the contacts.
    std::vector<PropId> lift(const std::vector<std::string>& state, const SymbolTable& symbols) {
      std::vector<PropId> props;
      for (const auto& name : state) {
        auto [it, added] = names.try_emplace(name);
        if (added) {
          const std::string lifted = lift_proposition(name, binding);
          it->second.id = symbols.find(lifted);
          misfit += vm->fit.unseen(lifted) ? 1 : 0;
          if (vm->contacts.forbidden(lifted)) {
            auto [c, fresh] = contact_index.try_emplace(lifted, static_cast<int>(contact_names.size()));
            if (fresh) {
              contact_names.push_back(name);
              held.push_back(0);
              last_counted.push_back(-1);
            }
            it->second.contact = c->second;
          }
        }
        if (it->second.id) props.push_back(*it->second.id);
        if (const int c = it->second.contact; c >= 0 && last_counted[c] != states) {
          ++held[c];
          last_counted[c] = states;
        }
      }
      ++states;
      return props;
    }
    // The contact that breaks the rule over the states so far: held in some
    // (it is counted) but not in all of them.
    std::optional<std::string> broken_contact() const {
      for (std::size_t c = 0; c < held.size(); ++c) {
        if (held[c] < states) return contact_names[c];
      }
      return std::nullopt;
    }
  };

  explicit Stream(std::size_t max_events) : log(max_events) {}

  std::string id;
  std::string client;  // who opened it, for the per-client share; set once at create
  std::shared_ptr<const RecognitionSnapshot> snap;
  RecognitionTarget target;

  std::mutex mu;  // guards everything below but `log` (which locks itself)
  std::vector<std::unique_ptr<Rec>> recs;
  std::set<std::string> keys;
  std::set<std::string> objects;
  std::int64_t step = 0;
  EventLog log;
  std::int64_t last_event = 0;  // the id of the last event appended to `log`
  bool closed = false;
  int watchers = 0;
  Clock::time_point last_active = Clock::now();

  // Recognizers and the bytes they hold (StreamingRecognizer::state_bytes).
  struct Load {
    std::size_t recognizers = 0, bytes = 0;
  };
  // What all streams hold (Streams::totals_), and the limits of this stream
  // and of all of them.
  std::shared_ptr<StreamTotals> totals;
  std::size_t max_recognizers = kMaxBindings;
  std::size_t max_total_recognizers = kMaxBindings;
  std::size_t max_total_bytes = 0;
  Load held;                       // what this stream's recognizers count in `totals`
  std::vector<std::size_t> per_verb;  // recognizers of each of target.verbs

  // A recognizer of `vm`: its state, the Rec around it and a margin for the
  // few names a binding lifts.
  static std::size_t bytes_of(const VerbMachines& vm) {
    return sizeof(Rec) + 1024 + StreamingRecognizer::state_bytes(*vm.program);
  }
  // The recognizers `search` adds to those of this stream, and their bytes
  // (a search over more objects finds every binding already here).
  Load fresh_in(const std::vector<std::vector<RoleBinding>>& search) const {
    Load l;
    for (std::size_t v = 0; v < search.size(); ++v) {
      const std::size_t n = search[v].size() > per_verb[v] ? search[v].size() - per_verb[v] : 0;
      l.recognizers += n;
      l.bytes += n * bytes_of(*target.verbs[v]);
    }
    return l;
  }

  // The problem when a batch of `states` over `recognizers` recognizers
  // would cost more than `max_work`: each recognizer lifts every state's
  // propositions and steps its machines (StreamingRecognizer::step_work).
  std::optional<Problem> batch_work_problem(const std::vector<std::vector<std::string>>& states,
                                            std::size_t recognizers, std::size_t max_work) const {
    const std::size_t per_step = step_work(target);
    std::size_t cells = 0;
    for (const auto& st : states) cells += 1 + st.size();  // each bounded by the body
    const std::size_t work = saturating_mul(recognizers, saturating_add(cells, saturating_mul(states.size(), per_step)));
    if (work <= max_work) return std::nullopt;
    return too_much_work("the batch's recognition work, " + std::to_string(recognizers) + " recognizers x (" +
                             std::to_string(cells) + " state cells + " + std::to_string(states.size()) +
                             " states x " + std::to_string(per_step) + " per state),",
                         work, max_work, "max-recognition-work", "states");
  }

  void give_back(Load l) {
    std::lock_guard lock(totals->mu);
    totals->recognizers -= l.recognizers;
    totals->bytes -= l.bytes;
  }

  void close_locked() {
    if (!closed && totals) give_back(held);
    closed = true;
    log.close();
  }

  // The binding search over `objs` within this stream's limit; its error
  // names the flag.
  Result<std::vector<std::vector<RoleBinding>>> search(const std::set<std::string>& objs, std::string_view subject) const {
    auto found = search_bindings(target.roles, target.binding, objs, max_recognizers, subject);
    if (!found) {
      Error e = found.error();
      e.message += " (the server's --max-stream-recognizers)";
      return e;
    }
    return found;
  }
  // An error when `more` would pass the limits of all streams together;
  // otherwise it is counted (under the totals' lock, so that concurrent
  // batches cannot pass them together).
  Status count(Load more) {
    std::lock_guard lock(totals->mu);
    const std::string need = std::to_string(more.recognizers) + " more recognizers would hold " +
                             std::to_string(more.bytes) + " bytes";
    if (more.bytes > max_total_bytes) {
      return Error{ErrorCode::kInvalid,
                   need + ", more than the server's --max-stream-memory (" + std::to_string(max_total_bytes) +
                       ") for all streams together: give a binding for some roles",
                   "binding"};
    }
    if (totals->recognizers + more.recognizers > max_total_recognizers) {
      return Error{ErrorCode::kUnavailable,
                   "the open streams hold " + std::to_string(totals->recognizers) + " recognizers; " +
                       std::to_string(more.recognizers) + " more would pass the server's --max-total-recognizers (" +
                       std::to_string(max_total_recognizers) + "): close a stream or retry later"};
    }
    if (totals->bytes + more.bytes > max_total_bytes) {
      return Error{ErrorCode::kUnavailable, "the open streams' recognizers hold " + std::to_string(totals->bytes) +
                                                " bytes; " + need + ", past the server's --max-stream-memory (" +
                                                std::to_string(max_total_bytes) + "): close a stream or retry later"};
    }
    totals->recognizers += more.recognizers;
    totals->bytes += more.bytes;
    return Status::Ok();
  }
  // What push() counted before its batch, that extend() takes before
  // counting more; push() gives back what is left.
  Load reserved;

  // Adds the recognizers of bindings not seen yet, starting at `step`.
  Status extend() {
    auto search = this->search(objects, "the stream's objects allow");
    if (!search) return search.error();
    const Load fresh = fresh_in(*search);
    const Load taken{std::min(fresh.recognizers, reserved.recognizers), std::min(fresh.bytes, reserved.bytes)};
    if (auto st = count({fresh.recognizers - taken.recognizers, fresh.bytes - taken.bytes}); !st) return st;
    reserved = {reserved.recognizers - taken.recognizers, reserved.bytes - taken.bytes};
    held = {held.recognizers + fresh.recognizers, held.bytes + fresh.bytes};
    for (std::size_t v = 0; v < target.verbs.size(); ++v) {
      for (auto& b : (*search)[v]) {
        if (keys.insert(binding_key(target.verbs[v]->verb, b)).second) {
          recs.push_back(std::make_unique<Rec>(target.verbs[v], std::move(b), step));
          ++per_verb[v];
        }
      }
    }
    return Status::Ok();
  }
};

Result<json> Streams::create(std::shared_ptr<const RecognitionSnapshot> snap, RecognitionTarget target,
                             const std::string& client) {
  auto s = std::make_shared<Stream>(options_.max_buffered_events);
  s->id = random_hex_id();
  s->client = client;
  s->snap = std::move(snap);
  s->target = std::move(target);
  s->totals = totals_;
  s->max_recognizers = options_.max_recognizers;
  s->max_total_recognizers = options_.max_total_recognizers;
  s->max_total_bytes = options_.max_total_recognizer_bytes;
  s->per_verb.assign(s->target.verbs.size(), 0);
  for (const auto& [role, object] : s->target.binding) s->objects.insert(object);
  if (auto st = s->extend(); !st) return st.error();
  json verbs = json::array();
  for (const auto* vm : s->target.verbs) verbs.push_back(vm->verb);
  json out{{"id", s->id},
           {"verbs", std::move(verbs)},
           {"binding", binding_json(s->target.binding)},
           {"steps", 0},
           {"recognizers", s->recs.size()},
           {"idle_timeout_seconds", std::chrono::duration<double>(options_.idle_timeout).count()},
           {"states_url", "/v1/streams/" + s->id + "/states"},
           {"events_url", "/v1/streams/" + s->id + "/events"}};
  std::lock_guard lock(mu_);
  expire_locked(Clock::now());
  if (streams_.size() >= options_.max_streams) {
    s->close_locked();  // gives its recognizers back
    return Error{ErrorCode::kUnavailable,
                 "at most " + std::to_string(options_.max_streams) + " streams may be open (--max-streams); close one first"};
  }
  auto& held = client_streams_[client];
  if (held >= options_.max_streams_per_client) {
    if (held == 0) client_streams_.erase(client);
    return Error{ErrorCode::kUnavailable,
                 "this client (API key, or address without keys) holds " + std::to_string(held) +
                     " open streams, its share (--max-streams-per-client " +
                     std::to_string(options_.max_streams_per_client) + "); close one first",
                 "client"};
  }
  ++held;
  streams_.emplace(s->id, std::move(s));
  return out;
}

void Streams::expire_locked(Clock::time_point now) {
  for (auto it = streams_.begin(); it != streams_.end();) {
    auto& s = *it->second;
    // A stream whose lock is held is in use (a batch, a read), so not idle:
    // waiting for it here would hold the registry, and with it every other
    // stream's requests, for as long as that batch runs.
    std::unique_lock lock(s.mu, std::try_to_lock);
    if (!lock.owns_lock()) {
      ++it;
      continue;
    }
    if (s.closed || (s.watchers == 0 && now - s.last_active > options_.idle_timeout)) {
      s.close_locked();
      lock.unlock();
      forget_stream_locked(s);
      it = streams_.erase(it);
    } else {
      ++it;
    }
  }
}

std::shared_ptr<Streams::Stream> Streams::find(const std::string& id) {
  std::lock_guard lock(mu_);
  expire_locked(Clock::now());
  auto it = streams_.find(id);
  return it == streams_.end() ? nullptr : it->second;
}

Result<json> Streams::push(const std::string& id, const std::vector<std::vector<std::string>>& states,
                           std::optional<Problem>* refused) {
  auto s = find(id);
  if (!s) return no_stream(id);
  std::lock_guard lock(s->mu);
  if (s->closed) return no_stream(id);
  // Check the binding search over every object of the batch and count its
  // new recognizers before any state changes the stream, so that a refused
  // batch leaves it (and the total) as it was.
  struct GiveBack {
    Stream& s;
    ~GiveBack() {
      s.give_back(s.reserved);
      s.reserved = {};
    }
  } give_back{*s};
  {
    std::set<std::string> all = s->objects;
    for (const auto& st : states) add_objects(st, all);
    Stream::Load more;
    if (all.size() != s->objects.size()) {
      auto search = s->search(all, "these states' objects allow");
      if (!search) return search.error();
      more = s->fresh_in(*search);
    }
    if (auto problem = s->batch_work_problem(states, s->recs.size() + more.recognizers, options_.max_batch_work)) {
      Error e{problem->detail, "states"};
      if (refused) *refused = std::move(problem);
      return e;
    }
    if (more.recognizers > 0) {
      if (auto st = s->count(more); !st) return st.error();
      s->reserved = more;
    }
  }
  struct StepEvent {
    const Stream::Rec* rec;
    RecognitionEvent event;
    std::optional<std::string> rejected_by;  // an acceptance the contact rule refuses: the contact
  };
  json out = json::array();
  std::vector<RecognitionEvent> evs;
  std::vector<StepEvent> step_events;
  const auto& symbols = s->snap->symbols;
  for (const auto& st : states) {
    const std::size_t before = s->objects.size();
    add_objects(st, s->objects);
    if (s->objects.size() != before) {
      if (auto ok = s->extend(); !ok) return ok.error();  // checked above
    }
    step_events.clear();
    for (auto& rec : s->recs) {
      evs.clear();
      rec->recognizer.push(State(rec->lift(st, symbols)), evs);
      for (auto& e : evs) {
        e.step += rec->offset;
        if (e.kind != RecognitionEvent::Kind::kProgress) e.start += rec->offset;
        std::optional<std::string> rejected_by;
        if (e.kind == RecognitionEvent::Kind::kAccepted) rejected_by = rec->broken_contact();
        step_events.push_back({rec.get(), e, std::move(rejected_by)});
      }
    }
    // Rival assignments of the same objects: the best fitting report.
    const auto kept = best_fits(
        step_events.size(),
        [&](std::size_t i) {
          const auto& [rec, e, rejected_by] = step_events[i];
          const int kind = rejected_by ? -1 : static_cast<int>(e.kind);
          return std::make_tuple(rec->vm->verb, kind, e.step, e.start, e.stage, e.distance,
                                 bound_objects(rec->binding));
        },
        [&](std::size_t i) { return step_events[i].rec->misfit; });
    for (std::size_t i : kept) {
      const auto& [rec, e, rejected_by] = step_events[i];
      const std::string name = rejected_by ? "rejected" : std::string(event_name(e.kind));
      const std::int64_t event_id = ++s->last_event;  // the log numbers events the same way, from 1
      json j{{"id", event_id}, {"event", name}, {"verb", rec->vm->verb}, {"binding", binding_json(rec->binding)},
             {"step", e.step}};
      if (e.kind == RecognitionEvent::Kind::kProgress) {
        j["stage"] = e.stage;
        j["stages"] = e.stages;
        j["distance"] = e.distance;
      } else {
        j["start"] = e.start;
      }
      if (rejected_by) j["contact"] = *rejected_by;
      s->log.append(name, j);
      out.push_back(std::move(j));
    }
    ++s->step;
  }
  s->last_active = Clock::now();
  return json{{"id", s->id}, {"steps", s->step}, {"recognizers", s->recs.size()}, {"events", std::move(out)}};
}

Result<json> Streams::describe(const std::string& id) {
  auto s = find(id);
  if (!s) return no_stream(id);
  std::lock_guard lock(s->mu);
  json verbs = json::array();
  for (const auto* vm : s->target.verbs) verbs.push_back(vm->verb);
  return json{{"id", s->id},
              {"verbs", std::move(verbs)},
              {"binding", binding_json(s->target.binding)},
              {"steps", s->step},
              {"recognizers", s->recs.size()},
              {"last_event_id", s->last_event},
              {"event_connections", s->watchers},
              {"idle_timeout_seconds", std::chrono::duration<double>(options_.idle_timeout).count()}};
}

bool Streams::close(const std::string& id) {
  std::shared_ptr<Stream> s;
  {
    std::lock_guard lock(mu_);
    auto it = streams_.find(id);
    if (it == streams_.end()) return false;
    s = it->second;
    forget_stream_locked(*s);
    streams_.erase(it);
  }
  std::lock_guard lock(s->mu);
  const bool was_open = !s->closed;
  s->close_locked();
  return was_open;
}

void Streams::forget_stream_locked(const Stream& s) {
  auto it = client_streams_.find(s.client);
  if (it == client_streams_.end()) return;
  if (--it->second == 0) client_streams_.erase(it);
}

Admission Streams::acquire_connection(const std::string& client) {
  std::lock_guard lock(mu_);
  if (connections_ >= options_.max_event_connections) return Admission::kAllTaken;
  auto it = client_connections_.find(client);
  if (it != client_connections_.end() && it->second >= options_.max_event_connections_per_client) {
    return Admission::kClientShareTaken;
  }
  ++connections_;
  ++client_connections_[client];
  return Admission::kAdmitted;
}

void Streams::release_connection(const std::string& client) {
  std::lock_guard lock(mu_);
  if (connections_ > 0) --connections_;
  auto it = client_connections_.find(client);
  if (it != client_connections_.end() && --it->second <= 0) client_connections_.erase(it);
}

Result<std::shared_ptr<Streams::Stream>> Streams::begin_events(const std::string& id) {
  auto s = find(id);
  if (!s) return no_stream(id);
  std::lock_guard lock(s->mu);
  if (s->closed) return no_stream(id);
  ++s->watchers;
  return s;
}

void Streams::end_events(Stream& s) {
  std::lock_guard lock(s.mu);
  if (s.watchers > 0) --s.watchers;
  s.last_active = Clock::now();
}

std::string Streams::next_events(Stream& s, std::int64_t* after, std::chrono::milliseconds wait, bool* finished) {
  std::string text = s.log.next(after, wait, finished);  // waits without holding s.mu
  std::lock_guard lock(s.mu);
  s.last_active = Clock::now();
  return text;
}

}  // namespace verbd::api
