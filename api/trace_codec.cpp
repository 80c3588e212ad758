#include "api/trace_codec.h"

#include <algorithm>
#include <optional>
#include <string_view>

#include <nlohmann/json.hpp>

#include "core/qual/fluent.h"
#include "core/qual/state.h"
#include "core/sim/tracks.h"

namespace verbd::api {

namespace {


Decoded<RelationalTrace> fail(Problem p) { return {std::nullopt, std::move(p)}; }

std::string type_name(const nlohmann::json& j) { return j.type_name(); }

// relational_of within the limits. `path` names the trace's steps
// in the fluent-count problem.
Decoded<RelationalTrace> relational_from_states(const Pmts& pmts, const SymbolTable& symbols,
                                                const TraceLimits& limits, const std::string& path) {
  RelationalTrace out = relational_of(pmts, symbols);
  if (out.fluents.size() > limits.max_fluents) {
    return fail(Problem::invalid("the trace has more than " + std::to_string(limits.max_fluents) + " fluents", path));
  }
  return {std::move(out), {}};
}

// The first member of `o` (an object) not in `allowed`, as a problem.
std::optional<Problem> unknown_member(const nlohmann::json& o, std::initializer_list<std::string_view> allowed,
                                      const std::string& path) {
  for (const auto& [k, v] : o.items()) {
    if (std::find(allowed.begin(), allowed.end(), k) != allowed.end()) continue;
    std::string names;
    for (auto a : allowed) names += (names.empty() ? "" : ", ") + std::string(a);
    return Problem::invalid("unknown member; expected " + names, path + "." + k);
  }
  return std::nullopt;
}

// {"states": [[prop, …], …]}: one set of true propositions per step.
// Consecutive identical states are collapsed (DESIGN.md §1) when the
// relational form is made.
class StatesFormat final : public TraceFormat {
 public:
  std::string key() const override { return "states"; }
  Decoded<RelationalTrace> decode(const nlohmann::json& trace, const std::string& path,
                                  const TraceLimits& limits) const override {
    const auto& states = trace["states"];
    const std::string sp = path + ".states";
    if (!states.is_array()) return fail(Problem::invalid("expected an array of states, got " + type_name(states), sp));
    if (states.empty()) return fail(Problem::invalid("the trace has 0 steps; at least 1 is needed", sp));
    if (states.size() > static_cast<std::size_t>(limits.max_steps)) {
      return fail(Problem::invalid("the trace has " + std::to_string(states.size()) + " steps; at most " +
                                       std::to_string(limits.max_steps) + " are accepted", sp));
    }
    SymbolTable symbols;
    Pmts pmts;
    pmts.reserve(states.size());
    for (std::size_t i = 0; i < states.size(); ++i) {
      const auto& s = states[i];
      const std::string ip = sp + "[" + std::to_string(i) + "]";
      if (!s.is_array()) return fail(Problem::invalid("expected an array of propositions, got " + type_name(s), ip));
      std::vector<PropId> ids;
      ids.reserve(s.size());
      for (std::size_t k = 0; k < s.size(); ++k) {
        const std::string kp = ip + "[" + std::to_string(k) + "]";
        if (auto p = check_proposition(s[k], kp, limits)) return fail(*p);
        ids.push_back(symbols.intern(s[k].get_ref<const std::string&>()));
      }
      pmts.emplace_back(std::move(ids));
    }
    return relational_from_states(pmts, symbols, limits, sp);
  }
};

// {"tracks": {"objects": [{name, className, radius?}, …], "frames": [[{x, y,
// heading?, vx?, vy?, omega?}, …one per object…], …one per step…]}}: raw
// object states (core/sim/tracks.h), turned into relational states by the
// WW2D extractor (core/sim/relations.h) and then treated like "states".
// Each decode interns into its own SymbolTable: decode() runs concurrently.
class TracksFormat final : public TraceFormat {
 public:
  std::string key() const override { return "tracks"; }
  Decoded<RelationalTrace> decode(const nlohmann::json& trace, const std::string& path,
                                  const TraceLimits& limits) const override {
    const auto& tracks = trace["tracks"];
    const std::string tp = path + ".tracks";
    if (!tracks.is_object()) {
      return fail(Problem::invalid("expected an object {objects, frames}, got " + type_name(tracks), tp));
    }
    if (auto e = unknown_member(tracks, {"objects", "frames"}, tp)) return fail(*e);
    // Sizes first, before anything is parsed or extracted.
    const auto& objects = tracks.contains("objects") ? tracks["objects"] : nlohmann::json();
    const auto& frames = tracks.contains("frames") ? tracks["frames"] : nlohmann::json();
    if (objects.is_array()) {
      if (objects.empty()) return fail(Problem::invalid("no objects; relations need at least 2", tp + ".objects"));
      for (std::size_t i = 0; i < objects.size(); ++i) {
        if (!objects[i].is_object()) continue;  // tracks_from_json says what is expected
        const std::string op = tp + ".objects[" + std::to_string(i) + "]";
        if (auto e = unknown_member(objects[i], {"name", "className", "radius"}, op)) return fail(*e);
      }
    }
    if (frames.is_array()) {
      if (frames.empty()) return fail(Problem::invalid("the trace has 0 steps; at least 1 is needed", tp + ".frames"));
      const std::size_t max_frames = std::min(sim::kMaxTrackFrames, static_cast<std::size_t>(limits.max_steps));
      if (frames.size() > max_frames) {
        return fail(Problem::invalid("the trace has " + std::to_string(frames.size()) + " frames; at most " +
                                         std::to_string(max_frames) + " are accepted", tp + ".frames"));
      }
      // Every ordered pair of objects gets up to three propositions per
      // step: bound the work and memory of the extraction.
      if (objects.is_array() && objects.size() <= sim::kMaxTrackObjects) {
        const std::size_t n = objects.size();
        const std::size_t pair_steps = n * (n - 1) * frames.size();
        if (pair_steps > kMaxTrackPairSteps) {
          return fail(Problem::invalid(std::to_string(objects.size()) + " objects over " + std::to_string(frames.size()) +
                                           " frames make " + std::to_string(pair_steps) +
                                           " (object pair, step) combinations; at most " +
                                           std::to_string(kMaxTrackPairSteps) +
                                           " are accepted: send fewer objects or a shorter trace", tp + ".frames"));
        }
      }
      for (std::size_t f = 0; f < frames.size(); ++f) {
        if (!frames[f].is_array()) continue;
        for (std::size_t i = 0; i < frames[f].size(); ++i) {
          if (!frames[f][i].is_object()) continue;
          const std::string sp = tp + ".frames[" + std::to_string(f) + "][" + std::to_string(i) + "]";
          if (auto e = unknown_member(frames[f][i], {"x", "y", "heading", "vx", "vy", "omega"}, sp)) return fail(*e);
        }
      }
    }
    auto parsed = sim::tracks_from_json(tracks);
    auto at = [&](const Error& e) { return e.where.empty() ? tp : tp + "." + e.where; };
    if (!parsed) return fail(Problem::invalid(parsed.error().message, at(parsed.error())));
    // Object names become proposition arguments: they must keep the
    // propositions parseable (for role lifting) and within the size limit.
    const auto& objs = parsed->objects;
    for (std::size_t i = 0; i < objs.size(); ++i) {
      const std::string np = tp + ".objects[" + std::to_string(i) + "].name";
      for (unsigned char c : objs[i].name) {
        if (c < 0x20 || c == 0x7f) return fail(Problem::invalid("object name contains a control character", np));
        if (c == '(' || c == ')' || c == ',') {
          return fail(Problem::invalid("object name contains '" + std::string(1, static_cast<char>(c)) +
                                           "', which a proposition like Collision(a,b) cannot hold", np));
        }
      }
    }
    // The longest proposition: the longest relation name over the two
    // longest object names.
    std::size_t longest = 0, second = 0;
    for (std::size_t i = 0; i < objs.size(); ++i) {
      if (objs[i].name.size() > objs[longest].name.size()) longest = i;
    }
    for (std::size_t i = 0; i < objs.size(); ++i) {
      if (i != longest) second = std::max(second, objs[i].name.size());
    }
    const std::size_t bytes = kLongestRelationName + 3 + objs[longest].name.size() + second;
    if (objs.size() > 1 && bytes > limits.max_proposition_bytes) {
      return fail(Problem::invalid("object name of " + std::to_string(objs[longest].name.size()) +
                                       " bytes makes propositions of " + std::to_string(bytes) + " bytes; at most " +
                                       std::to_string(limits.max_proposition_bytes) + " are accepted",
                                   tp + ".objects[" + std::to_string(longest) + "].name"));
    }
    SymbolTable symbols;
    auto pmts = sim::states_from_tracks(*parsed, symbols);
    if (!pmts) return fail(Problem::invalid(pmts.error().message, at(pmts.error())));
    return relational_from_states(*pmts, symbols, limits, tp + ".frames");
  }

 private:
  static constexpr std::size_t kMaxTrackPairSteps = 10'000'000;
  // "DistanceDecreased" / "DistanceIncreased": the longest in kRelationTable.
  static constexpr std::size_t kLongestRelationName = [] {
    std::size_t n = 0;
    for (const auto& r : sim::kRelationTable) n = std::max(n, std::char_traits<char>::length(r.name));
    return n;
  }();
};

// {"fluents": [{"p", "start", "end"}, …], "length"?}: intervals [start, end).
// Without "length" the trace ends at the largest end.
class FluentsFormat final : public TraceFormat {
 public:
  std::string key() const override { return "fluents"; }
  Decoded<RelationalTrace> decode(const nlohmann::json& trace, const std::string& path,
                                  const TraceLimits& limits) const override {
    const auto& fl = trace["fluents"];
    const std::string fp = path + ".fluents";
    if (!fl.is_array()) return fail(Problem::invalid("expected an array of fluents, got " + type_name(fl), fp));
    if (fl.size() > limits.max_fluents) {
      return fail(Problem::invalid("the trace has " + std::to_string(fl.size()) + " fluents; at most " +
                                       std::to_string(limits.max_fluents) + " are accepted", fp));
    }
    RelationalTrace out;
    out.fluents.reserve(fl.size());
    std::int64_t max_end = 0;
    for (std::size_t i = 0; i < fl.size(); ++i) {
      const auto& f = fl[i];
      const std::string ip = fp + "[" + std::to_string(i) + "]";
      if (!f.is_object()) return fail(Problem::invalid("expected an object {p, start, end}, got " + type_name(f), ip));
      for (const auto& [k, v] : f.items()) {
        if (k != "p" && k != "start" && k != "end") return fail(Problem::invalid("unknown member; expected p, start, end", ip + "." + k));
      }
      if (!f.contains("p")) return fail(Problem::invalid("missing member", ip + ".p"));
      if (auto p = check_proposition(f["p"], ip + ".p", limits)) return fail(*p);
      std::int64_t se[2];
      const char* names[2] = {"start", "end"};
      for (int n = 0; n < 2; ++n) {
        const std::string np = ip + "." + names[n];
        if (!f.contains(names[n])) return fail(Problem::invalid("missing member", np));
        const auto& v = f[names[n]];
        if (!v.is_number_integer()) return fail(Problem::invalid("expected an integer step, got " + type_name(v), np));
        se[n] = v.get<std::int64_t>();
        if (se[n] < 0 || se[n] > limits.max_steps) {
          return fail(Problem::invalid("step " + std::to_string(se[n]) + " is outside [0, " +
                                           std::to_string(limits.max_steps) + "]", np));
        }
      }
      if (se[1] < se[0]) {
        return fail(Problem::invalid("end " + std::to_string(se[1]) + " is before start " + std::to_string(se[0]) +
                                         " (intervals are [start, end), end >= start)", ip + ".end"));
      }
      max_end = std::max(max_end, se[1]);
      out.fluents.push_back({f["p"].get<std::string>(), static_cast<std::int32_t>(se[0]), static_cast<std::int32_t>(se[1])});
    }
    std::int64_t length = max_end;
    if (trace.contains("length")) {
      const auto& l = trace["length"];
      if (!l.is_number_integer()) return fail(Problem::invalid("expected an integer, got " + type_name(l), path + ".length"));
      length = l.get<std::int64_t>();
      if (length < max_end) {
        return fail(Problem::invalid("length " + std::to_string(length) + " is less than the largest fluent end " +
                                         std::to_string(max_end), path + ".length"));
      }
      if (length > limits.max_steps) {
        return fail(Problem::invalid("length is above " + std::to_string(limits.max_steps), path + ".length"));
      }
    }
    if (length <= 0) return fail(Problem::invalid("the trace has 0 steps; at least 1 is needed", fp));
    out.length = static_cast<std::int32_t>(length);
    return {std::move(out), {}};
  }
};

}  // namespace

std::optional<Problem> check_proposition(const nlohmann::json& p, const std::string& path, const TraceLimits& limits) {
  if (!p.is_string()) return Problem::invalid("expected a proposition string like \"Collision(a,b)\", got " + type_name(p), path);
  const auto& s = p.get_ref<const std::string&>();
  if (s.empty()) return Problem::invalid("empty proposition", path);
  if (s.size() > limits.max_proposition_bytes) {
    return Problem::invalid("proposition of " + std::to_string(s.size()) + " bytes; at most " +
                                std::to_string(limits.max_proposition_bytes) + " are accepted", path);
  }
  for (unsigned char c : s) {
    if (c < 0x20 || c == 0x7f) return Problem::invalid("proposition contains a control character", path);
  }
  return std::nullopt;
}

TraceCodecs::TraceCodecs() {
  add(std::make_unique<StatesFormat>());
  add(std::make_unique<FluentsFormat>());
  add(std::make_unique<TracksFormat>());
}

void TraceCodecs::add(std::unique_ptr<TraceFormat> format) { formats_.push_back(std::move(format)); }

std::vector<std::string> TraceCodecs::keys() const {
  std::vector<std::string> k;
  for (const auto& f : formats_) k.push_back(f->key());
  return k;
}

Decoded<DecodedTrace> TraceCodecs::decode(const nlohmann::json& trace, const std::string& path) const {
  std::string expected;
  for (const auto& k : keys()) expected += (expected.empty() ? "" : ", ") + k;
  if (!trace.is_object()) {
    return {std::nullopt, Problem::invalid("expected a trace object with one of: " + expected + "; got " + trace.type_name(), path)};
  }
  const TraceFormat* chosen = nullptr;
  for (const auto& f : formats_) {
    if (!trace.contains(f->key())) continue;
    if (chosen != nullptr) {
      return {std::nullopt, Problem::invalid("the trace holds both '" + chosen->key() + "' and '" + f->key() +
                                                 "'; give exactly one of: " + expected, path)};
    }
    chosen = f.get();
  }
  if (chosen == nullptr) return {std::nullopt, Problem::invalid("the trace holds none of: " + expected, path)};
  auto d = chosen->decode(trace, path, limits_);
  if (!d.ok()) return {std::nullopt, d.problem};
  if (auto p = check_trace_work(*d.value, work_, path)) return {std::nullopt, *p};
  return {DecodedTrace{chosen->key(), std::move(*d.value)}, {}};
}

}  // namespace verbd::api
