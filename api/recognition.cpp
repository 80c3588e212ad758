#include "api/recognition.h"

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <unordered_map>

#include "core/recognize/recognizer.h"

namespace verbd::api {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

json binding_object(const RoleBinding& b) {
  json j = json::object();
  for (const auto& [role, object] : b) j[role] = object;
  return j;
}

std::string binding_key(const std::string& verb, const RoleBinding& b) {
  std::string k = verb;
  for (const auto& [role, object] : b) k += '\n' + role + '=' + object;
  return k;
}

// The objects named as arguments of `names`, added to `out`.
void add_objects(const std::vector<std::string>& names, std::set<std::string>* out) {
  for (const auto& n : names) {
    auto p = parse_proposition(n);
    if (!p) continue;
    for (auto& a : p.value().args) out->insert(std::move(a));
  }
}

// Every full binding of `vm`'s roles that extends `fixed` with objects of
// `objects`, in the verb's role order. False (with a 422 problem naming
// binding) when there would be more than `limit`.
bool bindings_for(const VerbMachines& vm, const RoleBinding& given, const std::set<std::string>& objects,
                  std::size_t limit, std::vector<RoleBinding>* out, Problem* problem) {
  RoleBinding fixed;
  std::vector<std::string> free_roles;
  std::set<std::string> used;
  for (const auto& r : vm.roles) {
    auto it = std::find_if(given.begin(), given.end(), [&](const auto& p) { return p.first == r; });
    if (it != given.end()) {
      fixed.push_back(*it);
      used.insert(it->second);
    } else {
      free_roles.push_back(r);
    }
  }
  std::vector<std::string> avail;
  for (const auto& o : objects)
    if (!used.count(o)) avail.push_back(o);
  if (free_roles.size() > avail.size()) return true;  // cannot be bound (yet)
  std::vector<RoleBinding> cands{RoleBinding{}};
  if (!free_roles.empty()) {
    auto c = candidate_bindings(free_roles, avail, limit);
    if (!c) {
      *problem = Problem::invalid("verb '" + vm.verb + "': " + c.error().message, "binding");
      return false;
    }
    cands = std::move(c).value();
  }
  for (const auto& cand : cands) {
    RoleBinding full;
    for (const auto& r : vm.roles) {
      auto f = std::find_if(fixed.begin(), fixed.end(), [&](const auto& p) { return p.first == r; });
      if (f != fixed.end()) {
        full.push_back(*f);
        continue;
      }
      auto c = std::find_if(cand.begin(), cand.end(), [&](const auto& p) { return p.first == r; });
      if (c != cand.end()) full.push_back(*c);
    }
    out->push_back(std::move(full));
    if (out->size() > limit) {
      *problem = Problem::invalid("the binding search would try more than " + std::to_string(limit) +
                                      " (verb, binding) pairs: give a binding for some roles, or fewer verbs",
                                  "binding");
      return false;
    }
  }
  return true;
}

// Adds to `out` the lifted propositions a machine's labels name and, when it
// has stage stats, its demonstrations held.
void add_seen(const Vfsm& m, const SymbolTable& symbols, std::set<std::string>* out) {
  for (NodeId n = 0; n < m.node_count(); ++n) {
    for (const auto& [p, share] : m.stage_stats(n).share) out->insert(symbols.name(p));
    for (const auto& e : m.out_edges(n)) {
      for (PropId l : e.label.props()) out->insert(symbols.name(proposition_of(l)));
    }
  }
}

// Among found items, keeps those whose assignment fits best:
// items with the same key — their kind and steps, and the set of objects
// bound — are rivals (the same objects doing the same thing, their roles
// assigned differently), and only the rivals with the fewest unseen
// propositions stay. `key(i)` and `misfit(i)` describe item i; returns the
// indices kept, in order.
template <class Key, class Misfit>
std::vector<std::size_t> best_fits(std::size_t n, Key key, Misfit misfit) {
  using K = decltype(key(0));
  std::vector<K> keys;
  keys.reserve(n);
  std::map<K, std::size_t> best;
  for (std::size_t i = 0; i < n; ++i) {
    keys.push_back(key(i));
    auto [it, added] = best.try_emplace(keys.back(), misfit(i));
    if (!added) it->second = std::min(it->second, misfit(i));
  }
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < n; ++i) {
    if (misfit(i) == best.at(keys[i])) kept.push_back(i);
  }
  return kept;
}

// The objects of a binding, sorted: what rival assignments share.
std::vector<std::string> bound_objects(const RoleBinding& b) {
  std::vector<std::string> out;
  for (const auto& [role, object] : b) out.push_back(object);
  std::sort(out.begin(), out.end());
  return out;
}

std::string new_stream_id() {
  static std::mutex mu;
  static std::mt19937_64 rng{std::random_device{}()};
  std::lock_guard lock(mu);
  char buf[33];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(rng()),
                static_cast<unsigned long long>(rng()));
  return buf;
}

}  // namespace

bool VerbMachines::unseen(const std::string& lifted) const {
  if (seen.empty() || seen.count(lifted)) return false;
  auto p = parse_proposition(lifted);
  return p && !p->args.empty() && std::all_of(p->args.begin(), p->args.end(), [&](const std::string& a) {
           return std::find(roles.begin(), roles.end(), a) != roles.end();
         });
}

// ---------------------------------------------------------------- snapshot

std::shared_ptr<const RecognitionSnapshot> Recognizers::snapshot(Problem* problem) {
  return cache_.get([&] { return store_.generation(); }, [&] { return build_snapshot(problem); });
}

std::shared_ptr<const RecognitionSnapshot> Recognizers::build_snapshot(Problem* problem) {
  auto snap = std::make_shared<RecognitionSnapshot>();
  snap->generation = store_.generation();  // read before the models: a later write makes it stale
  auto verbs = store_.list_verbs();
  if (!verbs) {
    *problem = Problem::from_store(verbs.error());
    return nullptr;
  }
  auto pos = store_.list_models("vfsm-positive");
  auto neg = store_.list_models("vfsm-negative");
  if (!pos || !neg) {
    *problem = Problem::from_store(!pos ? pos.error() : neg.error());
    return nullptr;
  }
  auto machine_of = [&](const storage::Model& m) -> std::optional<Vfsm> {
    auto j = json::parse(m.body, nullptr, false);
    if (!j.is_object() || !j.contains("machine")) return std::nullopt;
    auto v = Vfsm::from_json(j["machine"], snap->symbols);
    if (!v) return std::nullopt;
    return std::move(v).value();
  };
  for (const auto& m : *pos) {
    auto v = std::find_if(verbs->begin(), verbs->end(), [&](const storage::Verb& x) { return x.name == m.verb; });
    if (v == verbs->end()) continue;
    auto machine = machine_of(m);
    if (!machine) {
      *problem = Problem{500, "internal", "the stored vfsm-positive of verb '" + m.verb + "' cannot be read", ""};
      return nullptr;
    }
    VerbMachines vm;
    vm.verb = m.verb;
    vm.roles = v->roles;
    vm.positive = std::move(*machine);
    vm.positive_version = m.version;
    if (vm.positive.has_stage_stats()) add_seen(vm.positive, snap->symbols, &vm.seen);
    snap->verbs.emplace(m.verb, std::move(vm));
  }
  for (const auto& m : *neg) {
    auto it = snap->verbs.find(m.verb);
    if (it == snap->verbs.end()) continue;
    auto machine = machine_of(m);
    if (!machine) {
      *problem = Problem{500, "internal", "the stored vfsm-negative of verb '" + m.verb + "' cannot be read", ""};
      return nullptr;
    }
    it->second.negative = std::move(*machine);
    it->second.negative_version = m.version;
    if (!it->second.seen.empty()) add_seen(it->second.negative, snap->symbols, &it->second.seen);
  }
  return snap;
}

std::optional<RecognitionTarget> Recognizers::target(const RecognitionSnapshot& snap,
                                                     const std::vector<std::string>& verbs,
                                                     const RoleBinding& binding, Problem* problem) {
  RecognitionTarget t;
  t.binding = binding;
  if (verbs.empty()) {
    for (const auto& [name, vm] : snap.verbs) t.verbs.push_back(&vm);
    if (t.verbs.empty()) {
      *problem = Problem::conflict("no verb has a Verb FSM yet: upload a demonstration labelled success");
      return std::nullopt;
    }
  } else {
    for (std::size_t i = 0; i < verbs.size(); ++i) {
      const std::string field = "verbs[" + std::to_string(i) + "]";
      auto it = snap.verbs.find(verbs[i]);
      if (it == snap.verbs.end()) {
        auto v = store_.get_verb(verbs[i]);
        if (!v) {
          Problem p = Problem::from_store(v.error());
          if (p.status == 404) p = Problem::not_found("no verb named '" + verbs[i] + "'", field);
          *problem = p;
        } else {
          *problem = Problem::conflict("verb '" + verbs[i] + "' has no Verb FSM yet: upload a demonstration labelled "
                                       "success", field);
        }
        return std::nullopt;
      }
      if (std::find(t.verbs.begin(), t.verbs.end(), &it->second) == t.verbs.end()) t.verbs.push_back(&it->second);
    }
  }
  for (const auto& [role, object] : binding) {
    const bool known = std::any_of(t.verbs.begin(), t.verbs.end(), [&](const VerbMachines* vm) {
      return std::find(vm->roles.begin(), vm->roles.end(), role) != vm->roles.end();
    });
    if (!known) {
      std::string roles;
      for (const auto* vm : t.verbs) {
        for (const auto& r : vm->roles) roles += (roles.empty() ? "" : ", ") + vm->verb + "." + r;
      }
      *problem = Problem::invalid("'" + role + "' is not a role of the verbs asked for (roles: " + roles + ")",
                                  "binding." + role);
      return std::nullopt;
    }
  }
  return t;
}

std::optional<json> Recognizers::recognize(const RecognitionSnapshot& snap, const RecognitionTarget& target,
                                           const storage::RelationalTrace& trace, Problem* problem) {
  // Distinct proposition names, and the objects they mention.
  std::vector<std::string> names;
  std::unordered_map<std::string, std::size_t> index;
  std::vector<std::size_t> fluent_name(trace.fluents.size());
  for (std::size_t i = 0; i < trace.fluents.size(); ++i) {
    auto [it, added] = index.emplace(trace.fluents[i].prop, names.size());
    if (added) names.push_back(trace.fluents[i].prop);
    fluent_name[i] = it->second;
  }
  std::set<std::string> objects;
  add_objects(names, &objects);
  for (const auto& [role, object] : target.binding) {
    if (!objects.count(object)) {
      *problem = Problem::invalid("object '" + object + "' does not appear in the trace", "binding." + role);
      return std::nullopt;
    }
  }
  std::vector<std::pair<const VerbMachines*, RoleBinding>> work;
  for (const auto* vm : target.verbs) {
    std::vector<RoleBinding> bs;
    if (!bindings_for(*vm, target.binding, objects, kMaxBindings, &bs, problem)) return std::nullopt;
    for (auto& b : bs) work.emplace_back(vm, std::move(b));
    if (work.size() > kMaxBindings) {
      *problem = Problem::invalid("the binding search would try more than " + std::to_string(kMaxBindings) +
                                      " (verb, binding) pairs: give a binding for some roles, or fewer verbs",
                                  "binding");
      return std::nullopt;
    }
  }
  struct Found {
    const VerbMachines* vm;
    const RoleBinding* binding;
    bool violation;
    Occurrence at;
    std::size_t misfit;
  };
  std::vector<Found> found;
  const auto length = static_cast<std::size_t>(std::max(trace.length, 0));
  // Per name under the binding: the lifted name, and its id when a label
  // could use it (a proposition the table lacks is in no label).
  std::vector<std::string> lifted(names.size());
  std::vector<std::optional<PropId>> ids(names.size());
  for (const auto& [vm, b] : work) {
    for (std::size_t n = 0; n < names.size(); ++n) {
      lifted[n] = lift_proposition(names[n], b);
      ids[n] = snap.symbols.find(lifted[n]);
    }
    std::vector<std::vector<PropId>> steps(length);
    for (std::size_t i = 0; i < trace.fluents.size(); ++i) {
      const auto& id = ids[fluent_name[i]];
      if (!id) continue;
      const auto& f = trace.fluents[i];
      for (std::int32_t s = std::max(f.start, 0); s < f.end && s < trace.length; ++s) {
        steps[static_cast<std::size_t>(s)].push_back(*id);
      }
    }
    Pmts pmts;
    pmts.reserve(length);
    for (auto& s : steps) pmts.emplace_back(std::move(s));
    const auto r = verbd::recognize(pmts, vm->positive, vm->negative.empty() ? nullptr : &vm->negative);
    if (r.occurrences.empty() && r.violations.empty()) continue;
    const std::size_t misfit =
        static_cast<std::size_t>(std::count_if(lifted.begin(), lifted.end(), [&](const std::string& l) {
          return vm->unseen(l);
        }));
    for (const auto& o : r.occurrences) found.push_back({vm, &b, false, o, misfit});
    for (const auto& v : r.violations) found.push_back({vm, &b, true, v, misfit});
  }
  json occurrences = json::array();
  json violations = json::array();
  const auto kept = best_fits(
      found.size(),
      [&](std::size_t i) {
        const Found& f = found[i];
        return std::make_tuple(f.vm->verb, f.violation, f.at.start, f.at.end, bound_objects(*f.binding));
      },
      [&](std::size_t i) { return found[i].misfit; });
  for (std::size_t i : kept) {
    const Found& f = found[i];
    if (f.violation) {
      violations.push_back({{"verb", f.vm->verb}, {"binding", binding_object(*f.binding)}, {"start", f.at.start},
                            {"step", f.at.end}});
    } else {
      occurrences.push_back({{"verb", f.vm->verb}, {"binding", binding_object(*f.binding)}, {"start", f.at.start},
                             {"end", f.at.end}});
    }
  }
  return json{{"occurrences", std::move(occurrences)},
              {"violations", std::move(violations)},
              {"bindings_searched", work.size()}};
}

// ---------------------------------------------------------------- streams

struct Streams::Stream {
  struct Rec {
    const VerbMachines* vm = nullptr;
    RoleBinding binding;
    std::int64_t offset = 0;  // the stream step of the recognizer's first state
    StreamingRecognizer recognizer;
    std::unordered_map<std::string, std::optional<PropId>> cache;
    std::size_t misfit = 0;  // the unseen propositions of the names in `cache` (VerbMachines::unseen)
    Rec(const VerbMachines* m, RoleBinding b, std::int64_t off)
        : vm(m), binding(std::move(b)), offset(off),
          recognizer(&m->positive, m->negative.empty() ? nullptr : &m->negative) {}
  };

  std::string id;
  std::shared_ptr<const RecognitionSnapshot> snap;
  RecognitionTarget target;

  std::mutex mu;
  std::condition_variable cv;
  std::vector<std::unique_ptr<Rec>> recs;
  std::set<std::string> keys;
  std::set<std::string> objects;
  std::int64_t step = 0;
  std::deque<std::pair<std::int64_t, std::string>> events;  // id, SSE text
  std::int64_t next_event = 1;
  bool closed = false;
  int watchers = 0;
  Clock::time_point last_active = Clock::now();

  // Adds the recognizers of bindings not seen yet, starting at `step`.
  bool extend(Problem* problem) {
    std::vector<std::pair<const VerbMachines*, RoleBinding>> fresh;
    std::size_t total = 0;
    for (const auto* vm : target.verbs) {
      std::vector<RoleBinding> bs;
      if (!bindings_for(*vm, target.binding, objects, kMaxBindings, &bs, problem)) return false;
      total += bs.size();
      if (total > kMaxBindings) {
        *problem = Problem::invalid("the stream's objects allow more than " + std::to_string(kMaxBindings) +
                                        " (verb, binding) pairs: give a binding for some roles, or fewer verbs",
                                    "binding");
        return false;
      }
      for (auto& b : bs) {
        if (!keys.count(binding_key(vm->verb, b))) fresh.emplace_back(vm, std::move(b));
      }
    }
    for (auto& [vm, b] : fresh) {
      keys.insert(binding_key(vm->verb, b));
      recs.push_back(std::make_unique<Rec>(vm, std::move(b), step));
    }
    return true;
  }
};

std::optional<json> Streams::create(std::shared_ptr<const RecognitionSnapshot> snap, RecognitionTarget target,
                                    Problem* problem) {
  auto s = std::make_shared<Stream>();
  s->id = new_stream_id();
  s->snap = std::move(snap);
  s->target = std::move(target);
  for (const auto& [role, object] : s->target.binding) s->objects.insert(object);
  if (!s->extend(problem)) return std::nullopt;
  json verbs = json::array();
  for (const auto* vm : s->target.verbs) verbs.push_back(vm->verb);
  json out{{"id", s->id},
           {"verbs", std::move(verbs)},
           {"binding", binding_object(s->target.binding)},
           {"steps", 0},
           {"recognizers", s->recs.size()},
           {"idle_timeout_seconds", std::chrono::duration<double>(options_.idle_timeout).count()},
           {"states_url", "/v1/streams/" + s->id + "/states"},
           {"events_url", "/v1/streams/" + s->id + "/events"}};
  std::lock_guard lock(mu_);
  expire_locked(Clock::now());
  if (streams_.size() >= options_.max_streams) {
    *problem = Problem{503, "too-many-streams",
                       "at most " + std::to_string(options_.max_streams) + " streams may be open; close one first", ""};
    return std::nullopt;
  }
  streams_.emplace(s->id, std::move(s));
  return out;
}

void Streams::expire_locked(Clock::time_point now) {
  for (auto it = streams_.begin(); it != streams_.end();) {
    auto& s = *it->second;
    std::unique_lock lock(s.mu);
    if (s.closed || (s.watchers == 0 && now - s.last_active > options_.idle_timeout)) {
      s.closed = true;
      s.cv.notify_all();
      lock.unlock();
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

namespace {
Problem no_stream(const std::string& id) {
  return Problem::not_found("no open stream '" + id + "' (unknown, closed, or expired after being idle)", "id");
}
}  // namespace

std::optional<json> Streams::push(const std::string& id, const std::vector<std::vector<std::string>>& states,
                                  Problem* problem) {
  auto s = find(id);
  if (!s) {
    *problem = no_stream(id);
    return std::nullopt;
  }
  std::lock_guard lock(s->mu);
  if (s->closed) {
    *problem = no_stream(id);
    return std::nullopt;
  }
  // Check the binding search over every object of the batch before any
  // state changes the stream, so that a refused batch leaves it as it was.
  {
    std::set<std::string> all = s->objects;
    for (const auto& st : states) add_objects(st, &all);
    if (all.size() != s->objects.size()) {
      std::size_t total = 0;
      for (const auto* vm : s->target.verbs) {
        std::vector<RoleBinding> bs;
        if (!bindings_for(*vm, s->target.binding, all, kMaxBindings, &bs, problem)) return std::nullopt;
        total += bs.size();
        if (total > kMaxBindings) {
          *problem = Problem::invalid("these states' objects allow more than " + std::to_string(kMaxBindings) +
                                          " (verb, binding) pairs: give a binding for some roles, or fewer verbs",
                                      "binding");
          return std::nullopt;
        }
      }
    }
  }
  json out = json::array();
  std::vector<RecognitionEvent> evs;
  std::vector<std::pair<const Stream::Rec*, RecognitionEvent>> step_events;
  const auto& symbols = s->snap->symbols;
  for (const auto& st : states) {
    const std::size_t before = s->objects.size();
    add_objects(st, &s->objects);
    if (s->objects.size() != before && !s->extend(problem)) return std::nullopt;  // checked above
    step_events.clear();
    for (auto& rec : s->recs) {
      std::vector<PropId> props;
      for (const auto& name : st) {
        auto [it, added] = rec->cache.try_emplace(name);
        if (added) {
          const std::string lifted = lift_proposition(name, rec->binding);
          it->second = symbols.find(lifted);
          rec->misfit += rec->vm->unseen(lifted) ? 1 : 0;
        }
        if (it->second) props.push_back(*it->second);
      }
      evs.clear();
      rec->recognizer.push(State(std::move(props)), evs);
      for (auto& e : evs) {
        e.step += rec->offset;
        if (e.kind != RecognitionEvent::Kind::kProgress) e.start += rec->offset;
        step_events.emplace_back(rec.get(), e);
      }
    }
    // Rival assignments of the same objects: the best fitting report.
    const auto kept = best_fits(
        step_events.size(),
        [&](std::size_t i) {
          const auto& [rec, e] = step_events[i];
          return std::make_tuple(rec->vm->verb, static_cast<int>(e.kind), e.step, e.start, e.stage, e.distance,
                                 bound_objects(rec->binding));
        },
        [&](std::size_t i) { return step_events[i].first->misfit; });
    for (std::size_t i : kept) {
      const auto& [rec, e] = step_events[i];
      json j{{"id", s->next_event},
             {"event", std::string(event_name(e.kind))},
             {"verb", rec->vm->verb},
             {"binding", binding_object(rec->binding)},
             {"step", e.step}};
      if (e.kind == RecognitionEvent::Kind::kProgress) {
        j["stage"] = e.stage;
        j["stages"] = e.stages;
        j["distance"] = e.distance;
      } else {
        j["start"] = e.start;
      }
      std::string text = "id: " + std::to_string(s->next_event) + "\nevent: " + std::string(event_name(e.kind)) +
                         "\ndata: " + j.dump() + "\n\n";
      s->events.emplace_back(s->next_event, std::move(text));
      ++s->next_event;
      if (s->events.size() > options_.max_buffered_events) s->events.pop_front();
      out.push_back(std::move(j));
    }
    ++s->step;
  }
  s->last_active = Clock::now();
  s->cv.notify_all();
  return json{{"id", s->id}, {"steps", s->step}, {"recognizers", s->recs.size()}, {"events", std::move(out)}};
}

std::optional<json> Streams::describe(const std::string& id, Problem* problem) {
  auto s = find(id);
  if (!s) {
    *problem = no_stream(id);
    return std::nullopt;
  }
  std::lock_guard lock(s->mu);
  json verbs = json::array();
  for (const auto* vm : s->target.verbs) verbs.push_back(vm->verb);
  return json{{"id", s->id},
              {"verbs", std::move(verbs)},
              {"binding", binding_object(s->target.binding)},
              {"steps", s->step},
              {"recognizers", s->recs.size()},
              {"last_event_id", s->next_event - 1},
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
    streams_.erase(it);
  }
  std::lock_guard lock(s->mu);
  const bool was_open = !s->closed;
  s->closed = true;
  s->cv.notify_all();
  return was_open;
}

bool Streams::acquire_connection() {
  std::lock_guard lock(mu_);
  if (connections_ >= options_.max_event_connections) return false;
  ++connections_;
  return true;
}

void Streams::release_connection() {
  std::lock_guard lock(mu_);
  if (connections_ > 0) --connections_;
}

int Streams::open_connections() const {
  std::lock_guard lock(mu_);
  return connections_;
}

std::shared_ptr<Streams::Stream> Streams::begin_events(const std::string& id, Problem* problem) {
  auto s = find(id);
  if (!s) {
    *problem = no_stream(id);
    return nullptr;
  }
  std::lock_guard lock(s->mu);
  if (s->closed) {
    *problem = no_stream(id);
    return nullptr;
  }
  ++s->watchers;
  return s;
}

void Streams::end_events(Stream& s) {
  std::lock_guard lock(s.mu);
  if (s.watchers > 0) --s.watchers;
  s.last_active = Clock::now();
}

std::string Streams::next_events(Stream& s, std::int64_t* after, std::chrono::milliseconds wait, bool* finished) {
  std::unique_lock lock(s.mu);
  auto pending = [&] { return s.closed || (!s.events.empty() && s.events.back().first > *after); };
  if (!pending()) s.cv.wait_for(lock, wait, pending);
  std::string text;
  for (const auto& [id, t] : s.events) {
    if (id <= *after) continue;
    text += t;
    *after = id;
  }
  s.last_active = Clock::now();
  *finished = s.closed;
  return text;
}

void Streams::wake_all() {
  std::lock_guard lock(mu_);
  for (auto& [id, s] : streams_) {
    std::lock_guard l(s->mu);
    s->cv.notify_all();
  }
}

}  // namespace verbd::api
