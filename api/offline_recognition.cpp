#include "api/offline_recognition.h"

#include <algorithm>
#include <optional>
#include <set>
#include <tuple>
#include <unordered_map>

#include "api/input.h"
#include "core/qual/fluent.h"
#include "core/recognize/recognizer.h"

namespace verbd::api {

namespace {

using nlohmann::json;

// Whether the lifted names `lifted` break the contact rule over the trace,
// and which trace name does: per lifted proposition, the steps in
// [0, length) its fluents cover (several names may lift to one), judged as
// ContactRule::breaks. The first name (in `names` order) that breaks it.
std::optional<std::size_t> contact_break(const ContactRule& rule, const std::vector<std::string>& lifted,
                                         const std::vector<std::size_t>& fluent_name,
                                         const RelationalTrace& trace) {
  if (!rule.enabled()) return std::nullopt;
  const auto length = static_cast<std::size_t>(std::max(trace.length, 0));
  std::unordered_map<std::string, std::vector<char>> held;  // forbidden lifted name → steps held
  for (std::size_t n = 0; n < lifted.size(); ++n) {
    if (rule.forbidden(lifted[n])) held.try_emplace(lifted[n], std::vector<char>(length, 0));
  }
  if (held.empty()) return std::nullopt;
  for (std::size_t i = 0; i < trace.fluents.size(); ++i) {
    auto it = held.find(lifted[fluent_name[i]]);
    if (it == held.end()) continue;
    const auto& f = trace.fluents[i];
    for (std::int32_t s = std::max(f.start, 0); s < f.end && s < trace.length; ++s) {
      it->second[static_cast<std::size_t>(s)] = 1;
    }
  }
  for (std::size_t n = 0; n < lifted.size(); ++n) {
    auto it = held.find(lifted[n]);
    if (it == held.end()) continue;
    const auto& steps = it->second;
    const bool some = std::find(steps.begin(), steps.end(), 1) != steps.end();
    const bool all = std::find(steps.begin(), steps.end(), 0) == steps.end();
    if (some && rule.breaks(lifted[n], all)) return n;
  }
  return std::nullopt;
}

// The distinct proposition names of the trace in order of first use, with
// the index into them of each fluent's name.
std::vector<std::string> distinct_names(const RelationalTrace& trace, std::vector<std::size_t>* fluent_name) {
  std::vector<std::string> names;
  std::unordered_map<std::string, std::size_t> index;
  fluent_name->assign(trace.fluents.size(), 0);
  for (std::size_t i = 0; i < trace.fluents.size(); ++i) {
    auto [it, added] = index.emplace(trace.fluents[i].prop, names.size());
    if (added) names.push_back(trace.fluents[i].prop);
    (*fluent_name)[i] = it->second;
  }
  return names;
}

}  // namespace

Result<std::size_t> recognition_pairs(const RecognitionTarget& target, const RelationalTrace& trace) {
  std::vector<std::size_t> fluent_name;
  std::set<std::string> objects;
  add_objects(distinct_names(trace, &fluent_name), objects);
  auto search = search_bindings(target.roles, target.binding, objects, kMaxBindings, "the binding search would try");
  if (!search) return search.error();
  std::size_t pairs = 0;
  for (const auto& bindings : *search) pairs += bindings.size();
  return pairs;
}

Result<json> recognize_trace(const RecognitionSnapshot& snap, const RecognitionTarget& target,
                             const RelationalTrace& trace) {
  // Distinct proposition names, and the objects they mention.
  std::vector<std::size_t> fluent_name;
  const std::vector<std::string> names = distinct_names(trace, &fluent_name);
  std::set<std::string> objects;
  add_objects(names, objects);
  for (const auto& [role, object] : target.binding) {
    if (!objects.count(object)) return Error{"object '" + object + "' does not appear in the trace", "binding." + role};
  }
  auto search = search_bindings(target.roles, target.binding, objects, kMaxBindings, "the binding search would try");
  if (!search) return search.error();
  std::vector<std::pair<const VerbMachines*, RoleBinding>> work;
  for (std::size_t v = 0; v < target.verbs.size(); ++v) {
    for (auto& b : (*search)[v]) work.emplace_back(target.verbs[v], std::move(b));
  }
  enum Kind { kOccurrence, kViolation, kRejected };
  struct Found {
    const VerbMachines* vm;
    const RoleBinding* binding;
    Kind kind;
    Occurrence at;
    std::size_t misfit;
    std::size_t contact = 0;  // kRejected: the index in `names` of the contact that broke the rule
  };
  std::vector<Found> found;
  // Per name under the binding: the lifted name, and its id when a label
  // could use it (a proposition the table lacks is in no label).
  std::vector<std::string> lifted(names.size());
  std::vector<std::optional<PropId>> ids(names.size());
  for (const auto& entry : work) {
    // Not a structured binding: clang 14 (the sanitizer builds) cannot capture one in a lambda.
    const auto& vm = entry.first;
    const auto& b = entry.second;
    for (std::size_t n = 0; n < names.size(); ++n) {
      lifted[n] = lift_proposition(names[n], b);
      ids[n] = snap.symbols.find(lifted[n]);
    }
    std::vector<Fluent> known;  // the fluents whose lifted name a label could use
    known.reserve(trace.fluents.size());
    for (std::size_t i = 0; i < trace.fluents.size(); ++i) {
      if (const auto& id = ids[fluent_name[i]]) known.push_back({*id, trace.fluents[i].start, trace.fluents[i].end});
    }
    const Pmts pmts = states_of(known, trace.length);
    const auto r = verbd::recognize(pmts, vm->positive, vm->negative_or_null(), vm->program);
    if (r.occurrences.empty() && r.violations.empty()) continue;
    // vm = vm: clang 14 cannot capture a structured binding.
    const std::size_t misfit =
        static_cast<std::size_t>(std::count_if(lifted.begin(), lifted.end(), [&, vm = vm](const std::string& l) {
          return vm->fit.unseen(l);
        }));
    const auto contact = r.occurrences.empty() ? std::nullopt : contact_break(vm->contacts, lifted, fluent_name, trace);
    for (const auto& o : r.occurrences) {
      found.push_back({vm, &b, contact ? kRejected : kOccurrence, o, misfit, contact.value_or(0)});
    }
    for (const auto& v : r.violations) found.push_back({vm, &b, kViolation, v, misfit});
  }
  json occurrences = json::array();
  json violations = json::array();
  json rejected = json::array();
  const auto kept = best_fits(
      found.size(),
      [&](std::size_t i) {
        const Found& f = found[i];
        return std::make_tuple(f.vm->verb, static_cast<int>(f.kind), f.at.start, f.at.end, bound_objects(*f.binding));
      },
      [&](std::size_t i) { return found[i].misfit; });
  for (std::size_t i : kept) {
    const Found& f = found[i];
    json j{{"verb", f.vm->verb}, {"binding", binding_json(*f.binding)}, {"start", f.at.start}};
    switch (f.kind) {
      case kOccurrence:
        j["end"] = f.at.end;
        occurrences.push_back(std::move(j));
        break;
      case kViolation:
        j["step"] = f.at.end;
        violations.push_back(std::move(j));
        break;
      case kRejected:
        j["end"] = f.at.end;
        j["contact"] = names[f.contact];
        rejected.push_back(std::move(j));
        break;
    }
  }
  return json{{"occurrences", std::move(occurrences)},
              {"violations", std::move(violations)},
              {"rejected", std::move(rejected)},
              {"bindings_searched", work.size()}};
}

}  // namespace verbd::api
