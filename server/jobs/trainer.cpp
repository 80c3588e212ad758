#include "server/jobs/trainer.h"

#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <iterator>
#include <random>
#include <utility>

#include <nlohmann/json.hpp>

#include "core/learn/signature.h"
#include "core/qual/relational_trace.h"
#include "core/qual/symbol_table.h"
#include "server/jobs/instance_id.h"

namespace verbd::jobs {

namespace {

using Clock = std::chrono::steady_clock;
using Traces = std::map<std::int64_t, RelationalTrace>;

std::vector<std::int64_t> ids_of(const Traces& traces) {
  std::vector<std::int64_t> ids;
  ids.reserve(traces.size());
  for (const auto& [id, trace] : traces) ids.push_back(id);
  return ids;
}

std::vector<RelationalTrace> traces_of(const Traces& traces) {
  std::vector<RelationalTrace> out;
  out.reserve(traces.size());
  for (const auto& [id, trace] : traces) out.push_back(trace);
  return out;
}

// This process's default name in the training claims: host, pid and a
// random number (a pid is reused across restarts and containers).
std::string default_owner() { return instance_id('/'); }

// How long a waiter with a cancel flag sleeps between looks at it.
constexpr std::chrono::milliseconds kCancelPoll{100};

// The memory estimate's fixed costs: what malloc keeps beside each block,
// and a std::map node's links (three pointers and the colour).
constexpr std::size_t kBlockOverhead = 16;
constexpr std::size_t kMapNode = 4 * sizeof(void*) + kBlockOverhead;

template <typename T>
std::size_t heap_bytes(const std::vector<T>& v) {
  return v.capacity() == 0 ? 0 : v.capacity() * sizeof(T) + kBlockOverhead;
}

// 0 for a string held in the object itself (the short-string buffer).
std::size_t heap_bytes(const std::string& s) {
  const auto object = reinterpret_cast<std::uintptr_t>(&s);
  const auto data = reinterpret_cast<std::uintptr_t>(s.data());
  const bool inline_buffer = data >= object && data < object + sizeof s;
  return inline_buffer ? 0 : s.capacity() + 1 + kBlockOverhead;
}

// One entry of a Traces map.
std::size_t entry_bytes(const RelationalTrace& trace) {
  return kMapNode + sizeof(std::int64_t) + estimated_bytes(trace);
}

}  // namespace

std::size_t estimated_bytes(const RelationalTrace& trace) {
  std::size_t n = sizeof trace + heap_bytes(trace.fluents);
  for (const auto& f : trace.fluents) n += heap_bytes(f.prop);
  return n;
}

std::size_t estimated_bytes(const Signature& signature) {
  std::size_t n = sizeof signature + heap_bytes(signature.tokens()) + heap_bytes(signature.rows());
  for (const auto& row : signature.rows()) n += heap_bytes(row);
  return n;
}

std::size_t estimated_bytes(const SymbolTable& symbols) {
  // Each name is held twice (the id's name and the hash map's key); a hash
  // node holds its link, key, id and cached hash; a bucket is one pointer.
  constexpr std::size_t kHashNode =
      sizeof(void*) + sizeof(std::string) + sizeof(PropId) + sizeof(std::size_t) + kBlockOverhead;
  std::size_t n = sizeof symbols;
  for (std::size_t id = 0; id < symbols.size(); ++id) {
    const std::size_t name = heap_bytes(symbols.name(static_cast<PropId>(id)));
    n += sizeof(std::string) + 2 * name + kHashNode + sizeof(void*);
  }
  return n;
}

// What the trainer knows of one verb between builds.
struct Trainer::VerbState {
  std::string name;          // the verb's, to tell a verb recreated under a reused id
  std::int64_t through = 0;  // the verb's change counter the last applied delta read
  Traces success, violation;  // the demonstrations that train, lifted, by id
  // The signature, the successes it was trained on (ascending) and those of
  // them it left out (past --max-alignment-work, ascending); the others are
  // its stored trained_on. Its symbol table was interned by the successes
  // in id order, as a retrain would.
  SymbolTable symbols;
  std::optional<Signature> signature;
  std::vector<std::int64_t> signature_ids, signature_left_out;
  // The stored models: each kind that exists, with its training set and version.
  std::map<ModelKind, std::vector<std::int64_t>> stored;
  std::map<ModelKind, std::int64_t> versions;
  // The verb's stored trained_through when `stored` last agreed with the
  // store (this process's read or write of the models); another process's
  // build moves the stored one past it. -1: unknown.
  std::int64_t stored_as_of = -1;
  std::uint64_t built = 0;       // when its last build began (Trainer::builds_): eviction order
  std::size_t trace_bytes = 0;   // estimated bytes of success and violation, kept as they change
  std::size_t bytes = 0;         // estimated bytes of the whole state after its last build

  void put(Traces& into, std::int64_t id, RelationalTrace trace) {
    trace_bytes += entry_bytes(trace);
    into.emplace(id, std::move(trace));
  }
  void drop(std::int64_t id) {
    for (Traces* traces : {&success, &violation}) {
      auto it = traces->find(id);
      if (it == traces->end()) continue;
      trace_bytes -= entry_bytes(it->second);
      traces->erase(it);
    }
  }
  void clear_traces() {
    success.clear();
    violation.clear();
    trace_bytes = 0;
  }
  std::size_t estimate() const {
    std::size_t n = sizeof *this + heap_bytes(name) + trace_bytes + estimated_bytes(symbols) +
                    heap_bytes(signature_ids) + heap_bytes(signature_left_out);
    if (signature) n += estimated_bytes(*signature) - sizeof *signature;  // the object is inside the optional
    for (const auto& [kind, ids] : stored) n += kMapNode + sizeof(kind) + sizeof(ids) + heap_bytes(ids);
    n += versions.size() * (kMapNode + sizeof(ModelKind) + sizeof(std::int64_t));
    return n;
  }
};

Trainer::Trainer(storage::Store& store, TrainerOptions options)
    : store_(store), options_(std::move(options)), owner_(options_.owner.empty() ? default_owner() : options_.owner) {}

Trainer::~Trainer() { shutdown(); }

Status Trainer::start() {
  {
    std::lock_guard lock(mu_);
    if (started_ || stopping_) return Status::Ok();
    started_ = true;
    listening_ = true;
  }
  store_.set_training_listener([this](std::int64_t verb_id, std::int64_t change) { notify(verb_id, change); });
  auto backlog = store_.training_backlog(true);
  if (!backlog) return Error{backlog.error().code, "cannot read the training backlog: " + backlog.error().message};
  {
    std::lock_guard lock(mu_);
    const auto now = Clock::now();
    for (const auto& b : *backlog) {
      auto& through = stored_through_[b.verb_id];
      through = std::max(through, b.trained_through);
      dirty_.emplace(b.verb_id, now);
    }
  }
  lease_thread_ = std::thread([this] { renew_claims(); });
  thread_ = std::thread([this] {
    // build() catches what training throws; this catches the rest (memory
    // running out in the bookkeeping), so no exception ends the thread.
    for (;;) {
      try {
        loop();
        return;
      } catch (...) {
        std::unique_lock lock(mu_);
        building_ = 0;
        done_cv_.notify_all();
        if (stopping_) return;
        work_cv_.wait_for(lock, options_.retry_backoff);
      }
    }
  });
  return Status::Ok();
}

void Trainer::shutdown() {
  bool detach = false;
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
    detach = std::exchange(listening_, false);
  }
  // The store calls no more notify() once this returns: the trainer may be
  // destroyed while the store lives on. Only the first shutdown touches the
  // store (the destructor's may come after the store is gone).
  if (detach) store_.set_training_listener({});
  stop_.store(true);
  work_cv_.notify_all();
  done_cv_.notify_all();
  lease_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (lease_thread_.joinable()) lease_thread_.join();
}

void Trainer::renew_claims() {
  std::unique_lock lock(mu_);
  while (!stopping_) {
    lease_cv_.wait_for(lock, std::max(options_.claim_lease / 3, std::chrono::milliseconds(1)));
    if (stopping_) return;
    lock.unlock();
    {
      std::lock_guard claim(claim_mu_);
      // A refusal (the lease ran out and another process took the verb)
      // changes nothing here: write_models refuses whichever build is stale.
      if (claimed_ != 0) (void)store_.claim_training(claimed_, owner_, options_.claim_lease);
    }
    lock.lock();
  }
}

void Trainer::poll_backlog() {
  auto backlog = store_.training_backlog(false);
  if (!backlog) return;  // the next poll reads it again
  std::lock_guard lock(mu_);
  const auto now = Clock::now();
  for (const auto& b : *backlog) {
    if (b.verb_id == building_) continue;  // its build reads the changes, or finds it claimed
    dirty_.emplace(b.verb_id, now);
  }
}

void Trainer::notify(std::int64_t verb_id, std::int64_t change) {
  {
    std::lock_guard lock(mu_);
    dirty_.emplace(verb_id, Clock::now());  // a verb backing off after a failure keeps its retry time
    // A change is committed for this id: it names a verb (a new one, when
    // SQLite reused a deleted verb's id). 0 comes from a deletion.
    if (change > 0) gone_.erase(verb_id);
  }
  work_cv_.notify_one();
}

bool Trainer::wait(std::int64_t verb_id, std::int64_t change, Clock::time_point deadline,
                   const std::atomic<bool>* cancel) {
  if (change <= 0) return true;
  std::unique_lock lock(mu_);
  if (!stored_through_.count(verb_id) && !gone_.count(verb_id)) {
    // A verb this process has not built yet: its stored counter.
    lock.unlock();
    auto v = store_.get_verb_by_id(verb_id);
    lock.lock();
    if (!v && v.error().code == ErrorCode::kNotFound) return false;
    if (v) {
      auto& through = stored_through_[verb_id];
      through = std::max(through, v->trained_through);
    }
  }
  // Until the change is reached, the verb is marked for a look every
  // poll_interval (unless it is being built or queued here): maybe another
  // process builds it or built it, which this process hears of from no
  // notification. The trainer claims it then: it builds the change, or
  // learns of the build elsewhere.
  auto next_look = Clock::now();
  for (;;) {
    auto it = stored_through_.find(verb_id);
    if (it != stored_through_.end() && it->second >= change) return true;
    if (stopping_ || gone_.count(verb_id) || (cancel && cancel->load())) return false;
    const auto now = Clock::now();
    if (now >= deadline) return false;
    if (now >= next_look) {
      if (building_ != verb_id && dirty_.emplace(verb_id, now).second) work_cv_.notify_one();
      next_look = now + options_.poll_interval;
    }
    auto wake = std::min(deadline, next_look);
    if (cancel) wake = std::min(wake, now + kCancelPoll);
    done_cv_.wait_until(lock, wake);
  }
}

std::optional<TrainedState> Trainer::trained(std::int64_t verb_id) const {
  std::lock_guard lock(mu_);
  auto it = trained_.find(verb_id);
  if (it == trained_.end()) return std::nullopt;
  return it->second;
}

bool Trainer::stopped() const { return stop_.load(); }

bool Trainer::gone(std::int64_t verb_id) const {
  std::lock_guard lock(mu_);
  return gone_.count(verb_id) > 0;
}

std::size_t Trainer::queue_length() const {
  std::lock_guard lock(mu_);
  return dirty_.size();
}

bool Trainer::building(std::int64_t verb_id) const {
  std::lock_guard lock(mu_);
  return building_ == verb_id;
}

TrainerStats Trainer::stats() const {
  std::lock_guard lock(mu_);
  return stats_;
}

void Trainer::loop() {
  std::unique_lock lock(mu_);
  std::int64_t last = 0;
  while (!stopping_) {
    if (Clock::now() >= next_poll_) {
      next_poll_ = Clock::now() + options_.poll_interval;
      lock.unlock();
      poll_backlog();
      lock.lock();
      continue;
    }
    // Round robin over the dirty verbs whose time has come, so a verb that
    // is written without pause does not starve the others.
    const auto now = Clock::now();
    std::int64_t verb = 0;
    auto next = next_poll_;
    auto pick = [&](auto from, auto to) {
      for (auto it = from; it != to && verb == 0; ++it) {
        if (it->second <= now) verb = it->first;
        else next = std::min(next, it->second);
      }
    };
    pick(dirty_.upper_bound(last), dirty_.end());
    pick(dirty_.begin(), dirty_.upper_bound(last));
    if (verb == 0) {
      work_cv_.wait_until(lock, next);
      continue;
    }
    dirty_.erase(verb);
    building_ = verb;
    last = verb;
    lock.unlock();
    const bool built = claim_and_build(verb);
    lock.lock();
    building_ = 0;
    if (!built && !stopping_) {
      const auto retry = Clock::now() + options_.retry_backoff;
      auto [it, fresh] = dirty_.emplace(verb, retry);
      if (!fresh) it->second = std::max(it->second, retry);
    }
    done_cv_.notify_all();
  }
}

bool Trainer::claim_and_build(std::int64_t verb_id) {
  auto claim = store_.claim_training(verb_id, owner_, options_.claim_lease);
  if (!claim && claim.error().code != ErrorCode::kNotFound) {
    record_failure("cannot claim the verb's training: " + claim.error().message);
    if (options_.on_error) {
      try {
        options_.on_error(verb_id, "cannot claim the verb's training: " + claim.error().message);
      } catch (...) {
      }
    }
    return false;
  }
  if (claim && !claim->granted) {
    // Another process builds the verb: what it stored so far wakes the
    // waiters here; while changes are pending, look again later.
    std::lock_guard lock(mu_);
    ++stats_.claims_refused;
    auto& through = stored_through_[verb_id];
    if (claim->trained_through > through) {
      through = claim->trained_through;
      trained_.erase(verb_id);  // stored elsewhere: the store tells its versions
    }
    if (claim->changes > claim->trained_through) {
      auto [it, fresh] = dirty_.emplace(verb_id, Clock::now() + options_.poll_interval);
      (void)it;
      (void)fresh;
    }
    return true;
  }
  // Granted (or the verb is gone: build() forgets it).
  if (claim) {
    std::lock_guard c(claim_mu_);
    claimed_ = verb_id;
  }
  const Status built = build(verb_id, claim ? claim->trained_through : -1);
  release_claim(verb_id);  // a build that stored nothing still holds it
  return static_cast<bool>(built);
}

void Trainer::release_claim(std::int64_t verb_id) {
  std::lock_guard c(claim_mu_);
  if (claimed_ != verb_id) return;
  claimed_ = 0;
  // A release that fails leaves the lease to run out.
  (void)store_.release_training(verb_id, owner_);
}

Status Trainer::build(std::int64_t verb_id, std::int64_t stored_through) {
  Status s = Status::Ok();
  try {
    s = build_unguarded(verb_id, stored_through);
  } catch (const std::exception& e) {
    s = Error{ErrorCode::kInternal, std::string("training threw: ") + e.what(), ""};
  } catch (...) {
    s = Error{ErrorCode::kInternal, "training threw an unknown exception", ""};
  }
  if (!s) {
    // The next build of the verb starts from a full read: nothing half
    // applied survives a failure.
    try {
      states_.erase(verb_id);
    } catch (...) {
    }
  }
  try {
    bound_memory();  // states dropped by a failure or a deletion leave the estimate
  } catch (...) {    // no memory for the eviction order: the next build's bound retries
  }
  const bool abandoned = !s && stop_.load();
  if (!s && !abandoned) record_failure(s.error().message);
  if (!s && !abandoned && options_.on_error) {
    try {
      options_.on_error(verb_id, s.error().message);
    } catch (...) {
    }
  }
  return s;
}

void Trainer::record_failure(const std::string& error) {
  std::lock_guard lock(mu_);
  ++stats_.builds_failed;
  stats_.last_error = error;
}

void Trainer::observe(ModelKind kind, double seconds) {
  std::lock_guard lock(mu_);
  auto& h = stats_.seconds[kind];
  ++h.count;
  h.sum += seconds;
  for (std::size_t i = 0; i < TrainerStats::kBuckets.size(); ++i) {
    if (seconds <= TrainerStats::kBuckets[i]) ++h.buckets[i];
  }
}

void Trainer::bound_memory() {
  std::size_t total = 0;
  for (auto it = states_.begin(); it != states_.end();) {
    if (!it->second) {  // a slot its build left empty
      it = states_.erase(it);
      continue;
    }
    total += it->second->bytes;
    ++it;
  }
  std::uint64_t evicted = 0;
  if (total > options_.max_memory_bytes) {
    std::vector<std::pair<std::uint64_t, std::int64_t>> by_age;  // (built, verb)
    by_age.reserve(states_.size());
    for (const auto& [verb, state] : states_) by_age.emplace_back(state->built, verb);
    std::sort(by_age.begin(), by_age.end());  // least recently built first
    for (const auto& [built, verb] : by_age) {
      if (total <= options_.max_memory_bytes) break;
      auto it = states_.find(verb);
      total -= it->second->bytes;
      states_.erase(it);
      ++evicted;
    }
  }
  std::lock_guard lock(mu_);
  stats_.memory_bytes = total;
  stats_.evictions += evicted;
}

void Trainer::forget(std::int64_t verb_id) {
  states_.erase(verb_id);
  std::lock_guard lock(mu_);
  forget_locked(verb_id);
}

void Trainer::forget_locked(std::int64_t verb_id) {
  gone_.insert(verb_id);
  stored_through_.erase(verb_id);
  trained_.erase(verb_id);
  done_cv_.notify_all();
}

void Trainer::verb_deleted(std::int64_t verb_id) {
  {
    std::lock_guard lock(mu_);
    forget_locked(verb_id);
    deleted_.insert(verb_id);               // the trainer thread drops its state at its next look
    dirty_.emplace(verb_id, Clock::now());
  }
  work_cv_.notify_one();
}

void Trainer::left_out_of_signature(std::int64_t verb_id, std::int64_t demonstration) const {
  if (!options_.on_left_out) return;
  options_.on_left_out(verb_id, demonstration,
                       "aligning it with the verb's signature would compute more than " +
                           std::to_string(options_.max_alignment_work) +
                           " match values (the server's --max-alignment-work); it is not in the signature");
}

Status Trainer::build_unguarded(std::int64_t verb_id, std::int64_t claimed_through) {
  {
    std::lock_guard lock(mu_);
    if (deleted_.erase(verb_id)) states_.erase(verb_id);
  }
  auto& slot = states_[verb_id];
  const bool cold = !slot;
  auto delta = store_.training_delta(verb_id, cold ? 0 : slot->through);
  if (!delta) {
    if (delta.error().code == ErrorCode::kNotFound) {
      forget(verb_id);  // deleted with its verb: nothing to train
      return Status::Ok();
    }
    return delta.error();
  }
  if (!cold && (delta->verb != slot->name || delta->through < slot->through)) {
    // Deleted and created again under the same id (SQLite reuses the
    // largest id) before this trainer looked: start over from a full read.
    states_.erase(verb_id);
    {
      std::lock_guard lock(mu_);
      stored_through_.erase(verb_id);
      trained_.erase(verb_id);
    }
    return build_unguarded(verb_id, claimed_through);
  }
  if (cold) slot = std::make_unique<VerbState>();
  VerbState& s = *slot;
  s.name = delta->verb;
  s.built = ++builds_;

  // Cold: what is stored, so that models whose training set is still right
  // are kept (and the signature seeded from its body instead of retrained).
  // Warm, but another process stored a build since this one's: its stored
  // training sets replace the ones this process remembers (the signature
  // held here stays: it is the signature of its own successes).
  std::optional<std::string> stored_signature;
  if (cold || claimed_through < 0 || s.stored_as_of != claimed_through) {
    auto models = store_.verb_models(verb_id);
    if (!models) return models.error();
    s.stored.clear();
    s.versions.clear();
    for (auto& m : *models) {
      s.stored[m.kind] = m.trained_on;
      s.versions[m.kind] = m.version;
      if (cold && m.kind == ModelKind::kSignature) stored_signature = std::move(m.body);
    }
    s.stored_as_of = claimed_through;
  }

  // The delta, applied.
  if (delta->full) s.clear_traces();
  for (auto id : delta->removed) s.drop(id);
  for (auto& d : delta->changed) {
    s.drop(d.id);
    if (d.excluded || !d.label) continue;
    if (*d.label == Label::kSuccess) s.put(s.success, d.id, std::move(d.lifted));
    else if (*d.label == Label::kViolation) s.put(s.violation, d.id, std::move(d.lifted));
  }
  s.through = delta->through;

  std::vector<storage::ModelUpdate> updates;
  // Adds the update of `kind` when what is stored is not what should be:
  // `want` says whether the kind should exist, `ids` its training set;
  // `trained` is the time already spent training it before body() (the
  // signature's alignments), counted with body()'s in its histogram.
  auto sync = [&](ModelKind kind, bool want, const std::vector<std::int64_t>& ids, const auto& body,
                  double trained = 0) {
    auto have = s.stored.find(kind);
    if (!want) {
      if (have != s.stored.end()) updates.push_back({kind, std::nullopt, {}});
    } else if (have == s.stored.end() || have->second != ids) {
      const auto t0 = Clock::now();
      std::string b = body();
      observe(kind, trained + std::chrono::duration<double>(Clock::now() - t0).count());
      updates.push_back({kind, std::move(b), ids});
    }
  };
  auto abandoned = [this] { return stop_.load(); };
  const Error stopping{ErrorCode::kUnavailable, "the trainer is shutting down", ""};

  // The signature.
  const auto success_ids = ids_of(s.success);
  const auto signature_t0 = Clock::now();
  if (success_ids.empty()) {
    s.signature.reset();
    s.signature_ids.clear();
    s.signature_left_out.clear();
    s.symbols = SymbolTable();
  } else if (cold && stored_signature) {
    // Seeded from the stored body when its successes are still the first
    // ones (then only the successes added above them are aligned below, as
    // after a warm build: a verb evicted from memory does not retrain); the
    // symbols interned by those successes in id order first, as the retrain
    // that made the body interned them. (A success the body left out is not
    // in its trained_on: below its last one, the body is retrained.)
    const auto& stored_ids = s.stored[ModelKind::kSignature];
    if (!stored_ids.empty() && stored_ids.size() <= success_ids.size() &&
        std::equal(stored_ids.begin(), stored_ids.end(), success_ids.begin())) {
      s.symbols = SymbolTable();
      for (auto id : stored_ids) (void)sequence_of(s.success.at(id), s.symbols);
      auto parsed = Signature::from_json_text(*stored_signature, s.symbols);
      // A body trained with other options (one stored before they changed)
      // is retrained: updated, it would not equal a retrain.
      if (parsed && parsed->options() == default_signature_options()) {
        s.signature = std::move(parsed).value();
        s.signature_ids = stored_ids;
        s.signature_left_out.clear();
      } else {
        s.stored.erase(ModelKind::kSignature);  // unreadable or outdated: retrained below
      }
    }
  }
  if (!success_ids.empty() && s.signature_ids != success_ids) {
    const bool extends = s.signature && !s.signature_ids.empty() && s.signature_ids.size() < success_ids.size() &&
                         std::equal(s.signature_ids.begin(), s.signature_ids.end(), success_ids.begin());
    if (extends) {
      // Only new successes, each above every id the signature holds: one
      // alignment each, as the retrain in id order would add them.
      for (std::size_t i = s.signature_ids.size(); i < success_ids.size(); ++i) {
        if (!s.signature->update_within(sequence_of(s.success.at(success_ids[i]), s.symbols),
                                        options_.max_alignment_work)) {
          left_out_of_signature(verb_id, success_ids[i]);
          s.signature_left_out.push_back(success_ids[i]);
        }
      }
    } else {
      s.symbols = SymbolTable();
      std::vector<std::size_t> left_out;
      s.signature = train_signature(traces_of(s.success), s.symbols, options_.max_alignment_work, &left_out);
      s.signature_left_out.clear();
      for (std::size_t i : left_out) {
        left_out_of_signature(verb_id, success_ids[i]);
        s.signature_left_out.push_back(success_ids[i]);
      }
    }
    s.signature_ids = success_ids;
  }
  std::vector<std::int64_t> signature_holds;
  std::set_difference(s.signature_ids.begin(), s.signature_ids.end(), s.signature_left_out.begin(),
                      s.signature_left_out.end(), std::back_inserter(signature_holds));
  const double signature_seconds = std::chrono::duration<double>(Clock::now() - signature_t0).count();
  sync(ModelKind::kSignature, !success_ids.empty(), signature_holds,
       [&] { return s.signature->to_json_text(s.symbols); }, signature_seconds);
  if (abandoned()) return stopping;

  // The Verb FSMs: both exist while the verb has any labelled demonstration
  // (the negative one empty without violations); each is retrained only
  // when its class's set changed.
  const bool any = !s.success.empty() || !s.violation.empty();
  sync(ModelKind::kVfsmPositive, any, success_ids, [&] {
    SymbolTable symbols;
    return train_vfsm_body(traces_of(s.success), symbols).dump();
  });
  if (abandoned()) return stopping;
  sync(ModelKind::kVfsmNegative, any, ids_of(s.violation), [&] {
    SymbolTable symbols;
    return train_vfsm_body(traces_of(s.violation), symbols, true).dump();
  });
  if (abandoned()) return stopping;

  std::int64_t stored_through = 0;
  {
    std::lock_guard lock(mu_);
    stored_through = stored_through_.count(verb_id) ? stored_through_[verb_id] : 0;
  }
  auto publish = [&] {
    // The memory bound before the waiters wake (it may evict s itself).
    s.bytes = s.estimate();
    const std::int64_t built_through = s.through;
    auto versions = s.versions;
    bound_memory();
    release_claim(verb_id);
    std::lock_guard lock(mu_);
    auto& through = stored_through_[verb_id];
    through = std::max(through, built_through);
    trained_[verb_id] = TrainedState{through, std::move(versions)};
    gone_.erase(verb_id);
    if (building_ == verb_id) building_ = 0;  // stored: what is left of the build is bookkeeping
    ++stats_.builds_ok;                       // counted before a waiter can look
    done_cv_.notify_all();
  };
  if (updates.empty() && s.through <= stored_through) {
    publish();  // nothing new (the warm-up of a caught-up verb)
    return Status::Ok();
  }
  auto written = store_.write_models(verb_id, s.through, updates);
  if (!written) {
    if (written.error().code == ErrorCode::kNotFound) {
      forget(verb_id);
      return Status::Ok();
    }
    // kConflict: the stored models moved under this build (only another
    // trainer on the same file could do that) or its read is stale: the
    // retry starts from a full read.
    return written.error();
  }
  for (const auto& u : updates) {
    if (u.body) s.stored[u.kind] = u.trained_on;
    else s.stored.erase(u.kind);
  }
  s.stored_as_of = s.through;
  s.versions.clear();
  for (const auto& m : *written) s.versions[m.kind] = m.version;
  publish();
  return Status::Ok();
}

}  // namespace verbd::jobs
