// The signature-pruned learner and its heuristics (see core/learn/vfsm.h):
// the positive traces' signature keeps the Allen tokens seen often enough,
// each trace keeps the fluents of surviving tokens, and a consistency step
// makes the generalized traces agree before the machine is built. Each
// helper below says why its rule exists.
#include <algorithm>
#include <map>
#include <set>
#include <tuple>
#include <unordered_map>

#include "core/learn/vfsm.h"
#include "core/learn/vfsm_paths.h"
#include "core/qual/proposition.h"

namespace verbd {

namespace {

// "(p equals q)" where q is p's relation with its two arguments swapped:
// a symmetric relation and its twin (DistanceDecreased(a,b) and (b,a)) hold
// over the same steps in every trace that has either, so the token says
// nothing about time and would keep any proposition seen often enough.
class TwinTokens {
 public:
  explicit TwinTokens(const SymbolTable& symbols) : symbols_(symbols) {}
  bool operator()(TokenKey key) {
    auto [it, fresh] = cache_.try_emplace(key, false);
    if (fresh) {
      const AllenToken t = AllenToken::from_key(key);
      if (t.rel == AllenRelation::kEquals) {
        auto a = parse_proposition(symbols_.name(t.first));
        auto b = parse_proposition(symbols_.name(t.second));
        it->second = a.ok() && b.ok() && a->relation == b->relation && a->args.size() == 2 &&
                     b->args.size() == 2 && a->args[0] == b->args[1] && a->args[1] == b->args[0];
      }
    }
    return it->second;
  }

 private:
  const SymbolTable& symbols_;
  std::map<TokenKey, bool> cache_;
};

// The most general paths of the traces (kept fluents and lengths) restricted
// to the propositions `props`; `covered`, when given, counts the traces that
// still have a non-empty path.
std::vector<Pmts> projected_paths(const std::vector<std::vector<Fluent>>& kept,
                                  const std::vector<std::int32_t>& lengths, const std::set<PropId>& props,
                                  std::size_t* covered = nullptr) {
  std::vector<Pmts> paths;
  if (covered) *covered = 0;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    std::vector<Fluent> fluents;
    for (const Fluent& f : kept[i]) {
      if (props.count(f.prop)) fluents.push_back(f);
    }
    auto pmts = pmts_from_fluents(fluents, std::max(lengths[i], trace_length(fluents)));
    if (!pmts) continue;
    Pmts path = normalise_path(*pmts);
    if (covered && !path.empty()) ++*covered;
    add_most_general(paths, std::move(path));
  }
  return paths;
}

// The consistency step: while the generalized traces disagree (more than one
// most general path), drop the least stable proposition — the one with the
// most fluents per trace holding it, i.e. the one that flickers (fluents split
// by a one-step gap count as one: a bump; a symmetric relation and its twin
// go together) — unless that would leave some trace without a path.
// Propositions that hold over long, single intervals in every trace (being
// at the place, touching the enemy) are what demonstrations share; the
// flicker of DistanceDecreased/Constant/Increased between them is what makes
// every demonstration's path its own. The propositions in `outcome` are
// never dropped (see until_outcome): then the paths may stay several.
//
// With `generalize` and an outcome (the traces end in contacts), every
// proposition but the `contacts` goes, whether the paths agree or not (still
// never leaving a trace without a path). The contacts are the events WW2D
// verbs are made of; the spatial relations between them (which way the
// agent faced, from which side it came, whether its distance fell at the
// last step) are incidental, and agreeing traces do not make them less so:
// go's demonstrations mostly face the place as they approach, and a machine
// learned from three that all did missed the go_via and avoid
// demonstrations that reached the place sideways or backwards. A trace set
// that ends in no contact (go violations: the agent left the place) keeps
// its relations: its contacts alone would say "touch the place".
std::vector<Pmts> consistent_paths(const std::vector<std::vector<Fluent>>& kept,
                                   const std::vector<std::int32_t>& lengths, const std::set<PropId>& outcome,
                                   const std::set<PropId>& contacts, bool generalize) {
  // Removal units: propositions with identical fluents in every trace.
  using Interval = std::tuple<std::size_t, std::int32_t, std::int32_t>;  // trace, start, end
  std::map<PropId, std::vector<Interval>> fluents_of;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    for (const Fluent& f : kept[i]) fluents_of[f.prop].push_back({i, f.start, f.end});
  }
  struct Unit {
    std::vector<PropId> props;
    double fluents_per_trace = 0;
    std::size_t traces = 0;  // that hold it
  };
  std::map<std::vector<Interval>, Unit> by_fluents;
  for (const auto& [p, list] : fluents_of) {
    Unit& u = by_fluents[list];
    u.props.push_back(p);
    std::set<std::size_t> traces;
    for (const Interval& f : list) traces.insert(std::get<0>(f));
    // Fluents split by a one-step gap count as one: a bump (the agent
    // touches the enemy, bounces, touches again) is not a flicker.
    constexpr std::int32_t kBumpSteps = 1;
    std::size_t fluents = 0;
    for (std::size_t k = 0; k < list.size(); ++k) {
      const bool bump = k > 0 && std::get<0>(list[k]) == std::get<0>(list[k - 1]) &&
                        std::get<1>(list[k]) - std::get<2>(list[k - 1]) <= kBumpSteps;
      if (!bump) ++fluents;
    }
    u.fluents_per_trace = static_cast<double>(fluents) / static_cast<double>(traces.size());
    u.traces = traces.size();
  }
  std::vector<Unit> units;
  for (auto& [k, u] : by_fluents) units.push_back(std::move(u));
  // Least stable first, then the least shared; the map order breaks ties,
  // so the order is deterministic.
  std::stable_sort(units.begin(), units.end(), [](const Unit& a, const Unit& b) {
    if (a.fluents_per_trace != b.fluents_per_trace) return a.fluents_per_trace > b.fluents_per_trace;
    return a.traces < b.traces;
  });
  std::set<PropId> alive;
  for (const Unit& u : units) alive.insert(u.props.begin(), u.props.end());
  std::size_t covered = 0;
  std::vector<Pmts> paths = projected_paths(kept, lengths, alive, &covered);
  const bool contacts_only = !outcome.empty() && generalize;
  for (const Unit& u : units) {
    if (contacts_only) {
      if (std::all_of(u.props.begin(), u.props.end(), [&](PropId p) { return contacts.count(p) > 0; })) continue;
    } else if (paths.size() <= 1) {
      break;
    }
    if (std::any_of(u.props.begin(), u.props.end(), [&](PropId p) { return outcome.count(p) > 0; })) continue;
    std::set<PropId> fewer = alive;
    for (PropId p : u.props) fewer.erase(p);
    std::size_t still = 0;
    auto next = projected_paths(kept, lengths, fewer, &still);
    // A proposition some trace cannot do without stays: every trace keeps
    // a path, so the machine still describes all of them.
    if (still < covered) continue;
    alive = std::move(fewer);
    paths = std::move(next);
  }
  return paths;
}

// The verb's outcome, `outcome`: the contacts at least `fraction` of the
// traces end with (both arrivals of meet, the catch of intercept) — a
// fraction, not all, so that one trace that goes on after the verb (a robot
// success stored whole) does not erase it. Returns each trace up to the
// first step at which all of them hold (a trace where they never do stays
// whole): the verb is done there, and what follows (the agent bouncing at
// the place) would only make the machine demand the same dwell of every
// trace. The consistency step keeps the
// outcome: meet's demonstrations arrive in either order, and dropping one
// arrival was what made its paths agree — the machine then recognized "the
// other reached the place" alone.
std::vector<FluentTrace> until_outcome(const std::vector<FluentTrace>& traces, const SymbolTable& symbols,
                                       double fraction, std::set<PropId>& outcome) {
  std::vector<std::int32_t> lengths;
  for (const FluentTrace& t : traces) lengths.push_back(std::max(t.length, trace_length(t.fluents)));
  std::map<PropId, std::size_t> ending;  // contact → traces that end holding it
  for (std::size_t i = 0; i < traces.size(); ++i) {
    std::set<PropId> last;
    for (const Fluent& f : traces[i].fluents) {
      if (f.end >= lengths[i] && as_contact(symbols.name(f.prop))) last.insert(f.prop);
    }
    for (PropId p : last) ++ending[p];
  }
  outcome.clear();
  const double need = std::max(1.0, fraction * static_cast<double>(traces.size()));
  for (const auto& [p, n] : ending) {
    if (static_cast<double>(n) >= need - 1e-9) outcome.insert(p);
  }
  if (outcome.empty()) return traces;
  std::vector<FluentTrace> out;
  std::vector<Fluent> of_outcome;  // a trace's fluents of the outcome's propositions
  for (std::size_t i = 0; i < traces.size(); ++i) {
    std::int32_t done = lengths[i] - 1;
    of_outcome.clear();
    for (const Fluent& f : traces[i].fluents) {
      if (outcome.count(f.prop)) of_outcome.push_back(f);
    }
    for (std::int32_t t = 0; t < lengths[i]; ++t) {
      std::size_t holding = 0;
      for (const Fluent& f : of_outcome) holding += f.start <= t && t < f.end;
      if (holding == outcome.size()) {
        done = t;
        break;
      }
    }
    FluentTrace cut;
    cut.length = done + 1;
    for (Fluent f : traces[i].fluents) {
      if (f.start > done) continue;
      f.end = std::min(f.end, done + 1);
      cut.fluents.push_back(f);
    }
    out.push_back(std::move(cut));
  }
  return out;
}

// A path that ends in the whole outcome ends in the outcome alone: the verb
// is done when its contacts hold, whatever else held at that step (go_via's
// agent moving away from the waypoint as it reached the place, which
// generated scenarios do not repeat), and closed_paths leaves that stage
// open. `end` is the outcome as a state. Paths that become equal merge.
std::vector<Pmts> outcome_ends(std::vector<Pmts> paths, const State& end) {
  std::vector<Pmts> out;
  for (Pmts& p : paths) {
    if (!p.empty() && p.back().is_superset_of(end)) p.back() = end;
    add_most_general(out, std::move(p));
  }
  return out;
}

std::set<PropId> contacts_of(const std::vector<std::vector<Fluent>>& kept, const SymbolTable& symbols) {
  std::set<PropId> out;
  for (const auto& k : kept) {
    for (const Fluent& f : k) {
      if (as_contact(symbols.name(f.prop))) out.insert(f.prop);
    }
  }
  return out;
}

// Closes every stage over the paths' contacts: a stage's label gets, for
// each contact the paths mention and the stage does not hold, its negated
// literal ("the leader at the place and the agent not"). A wait (empty
// stage) stays open, and so does a last stage that is `open_end` (the
// outcome alone, see outcome_ends; null: none): the verb is done when its
// outcome holds, whatever else is touching then — go_via's agent reaching
// a place that overlaps the waypoint while still on the waypoint. Only
// contacts are closed over: closing over every proposition would also
// demand, say, that the agent not face the place in a stage where it
// happened not to, which costs recall on demonstrations that differ in
// such incidental relations.
std::vector<Pmts> closed_paths(const std::vector<Pmts>& paths, const SymbolTable& symbols,
                               const State* open_end) {
  std::set<PropId> alphabet;
  for (const Pmts& p : paths) {
    for (const State& s : p) {
      for (PropId q : s.props()) {
        if (as_contact(symbols.name(q))) alphabet.insert(q);
      }
    }
  }
  std::vector<Pmts> out;
  for (const Pmts& p : paths) {
    Pmts closed;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const State& s = p[i];
      if (s.empty() || (open_end != nullptr && i + 1 == p.size() && s == *open_end)) {
        closed.push_back(s);
        continue;
      }
      std::vector<PropId> literals = s.props();
      for (PropId q : alphabet) {
        if (!s.contains(q)) literals.push_back(negated(q));
      }
      closed.push_back(State(std::move(literals)));
    }
    out.push_back(std::move(closed));
  }
  return out;
}


}  // namespace

SignatureVfsm learn_signature_vfsm(const std::vector<FluentTrace>& given,
                                   const SymbolTable& symbols,
                                   const SignatureVfsmOptions& options) {
  SignatureVfsm result;
  std::set<PropId> outcome;
  const std::vector<FluentTrace> traces =
      options.consistent ? until_outcome(given, symbols, options.fraction, outcome) : given;
  if (traces.empty()) {
    result.note = "no positive trace: the machine is empty";
    return result;
  }
  // The signature's alignment (one per trace, quadratic in its length) is
  // needed only when its weights decide which tokens survive; with
  // TokenSupport::kTraces the support is counted from the sequences alone,
  // so the daemon's learner does not align at all.
  const bool weighted = options.support == TokenSupport::kSignatureWeight;
  SignatureOptions so;
  so.prune_every = 0;  // the fraction below is the only pruning
  so.keep_rows = true;
  Signature sig(so);
  std::vector<QualitativeSequence> seqs;
  for (const FluentTrace& t : traces) {
    seqs.push_back(make_sequence(t.fluents, symbols, options.sequence));
    if (weighted) sig.update(seqs.back().tokens);
  }
  // Support of a token: the number of traces that hold it (twin tokens
  // excluded), for TokenSupport::kTraces.
  // Hashed: a trace holds thousands of tokens, each looked up below.
  std::unordered_map<TokenKey, std::int32_t> support;
  if (options.support == TokenSupport::kTraces) {
    TwinTokens twin(symbols);
    std::vector<TokenKey> held;  // a trace's distinct tokens
    for (const QualitativeSequence& q : seqs) {
      held.assign(q.tokens.begin(), q.tokens.end());
      std::sort(held.begin(), held.end());
      held.erase(std::unique(held.begin(), held.end()), held.end());
      for (TokenKey k : held) {
        if (!twin(k)) ++support[k];
      }
    }
  }
  auto support_of = [&](TokenKey k) -> std::int32_t {
    const auto it = support.find(k);
    return it != support.end() ? it->second : 0;
  };

  // Support of a proposition: the traces that hold it. With kTraces, a
  // proposition seen in the fraction is kept even when no token of it is:
  // an Allen token pins a relation between two fluents, and verbs with
  // interchangeable orders (meet: either arrives first) split every token
  // of a shared proposition between relations.
  std::map<PropId, std::int32_t> prop_support;
  for (const FluentTrace& t : traces) {
    std::set<PropId> in;
    for (const Fluent& f : t.fluents) in.insert(f.prop);
    for (PropId p : in) ++prop_support[p];
  }
  const double count = static_cast<double>(traces.size());
  for (double fraction = options.fraction;; fraction /= 2) {
    // Below one trace's worth the fraction keeps every token: the last try.
    const bool last = fraction * count <= 1.0;
    const double need = last ? 1.0 : fraction * count;
    std::set<std::uint32_t> surviving;  // uids, for kSignatureWeight
    for (const auto& tok : sig.tokens()) {
      if (tok.weight >= need - 1e-9) surviving.insert(tok.uid);
    }
    auto survives = [&](std::size_t i, std::size_t t) {
      if (options.support == TokenSupport::kSignatureWeight) return surviving.count(sig.rows()[i][t]) > 0;
      const std::int32_t n = support_of(seqs[i].tokens[t]);
      return n > 0 && n >= need - 1e-9;
    };
    std::vector<std::vector<Fluent>> kept(traces.size());
    std::vector<std::int32_t> lengths(traces.size());
    for (std::size_t i = 0; i < traces.size(); ++i) {
      std::vector<std::uint8_t> keep(traces[i].fluents.size(), 0);
      for (std::size_t t = 0; t < seqs[i].size(); ++t) {
        if (survives(i, t)) {
          keep[seqs[i].sources[t].first] = 1;
          keep[seqs[i].sources[t].second] = 1;
        }
      }
      for (std::size_t f = 0; f < keep.size(); ++f) {
        if (options.support == TokenSupport::kTraces && prop_support[traces[i].fluents[f].prop] >= need - 1e-9) {
          keep[f] = 1;
        }
        if (keep[f]) kept[i].push_back(traces[i].fluents[f]);
      }
      lengths[i] = traces[i].length;
    }
    std::set<PropId> all;
    for (const auto& k : kept) {
      for (const Fluent& f : k) all.insert(f.prop);
    }
    std::vector<Pmts> paths = options.consistent
                                  ? consistent_paths(kept, lengths, outcome, contacts_of(kept, symbols),
                                                     options.generalize)
                                  : projected_paths(kept, lengths, all);
    if (!paths.empty()) {
      const bool outcome_end = !outcome.empty() && options.generalize;
      const State end(std::vector<PropId>(outcome.begin(), outcome.end()));
      if (outcome_end) paths = outcome_ends(std::move(paths), end);
      if (options.closed) paths = closed_paths(paths, symbols, outcome_end ? &end : nullptr);
      result.machine = Vfsm::from_paths(paths);
      result.paths = std::move(paths);
      result.fraction_used = last ? 1.0 / count : fraction;
      if (result.fraction_used < options.fraction) {
        result.note = "pruning at fraction " + std::to_string(options.fraction) +
                      " left no fluent; used " + std::to_string(result.fraction_used);
      }
      return result;
    }
    if (last) break;
  }
  result.note = "no trace has an Allen token: the machine is empty";
  return result;
}

}  // namespace verbd
