// Verb FSMs (DESIGN.md §1): finite-state recognizers whose edges carry sets
// of propositions. An edge fires when the current state is a superset of its
// label; every inner node loops on itself while its in-edge's label holds.
// A label may also carry negated literals ("!Collision(agent,place)", see
// core/qual/state.h): then it holds when the state has every proposition of
// it and none of the negated ones (State::satisfies) — the signature
// learner closes its stages this way.
//
// This header holds the machine (vfsm.cpp) and the two learners' entry
// points (vfsm_core_learner.cpp, vfsm_signature_learner.cpp); the JSON codec
// is vfsm_json.cpp, the DOT writer vfsm_dot.h.
//
// Learners:
//  - core paths: each labelled trace (a collapsed PMTS) is a path; only the
//    most general paths are kept (path A contains path B when B is shorter
//    and some contiguous window of A is, state by state, a superset of B).
//  - signature-pruned: the positive traces' signature keeps the Allen tokens
//    seen in at least a fraction p of them; each trace keeps only the fluents
//    of surviving tokens, is collapsed, and the machine is built from these
//    generalized traces as above — after a consistency step that drops
//    flickering propositions until the generalized traces agree, or, when
//    they end in contacts, every proposition but the contacts (see
//    SignatureVfsmOptions; the refinements can be turned off).
// The machine: one chain per path, edges labelled with the destination
// state's propositions, merged into a prefix tree (subset construction on
// label sets: from one node, equal labels lead to one node); the chain ends —
// nodes without successors — are merged into one terminal. The graph is a
// DAG; every search over it is still cycle-safe (visited sets), so a machine
// read from JSON cannot hang a search.
//
// A Vfsm is an immutable value after construction: share it freely between
// threads. Propositions are ids of the SymbolTable given to the learner;
// models are lifted (role names) by the caller before learning.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/learn/signature.h"
#include "core/qual/fluent.h"
#include "core/qual/proposition.h"
#include "core/qual/result.h"
#include "core/qual/state.h"

namespace verbd {

using NodeId = std::uint32_t;

class Vfsm {
 public:
  static constexpr NodeId kStart = 0;
  static constexpr std::int32_t kUnreachable = std::numeric_limits<std::int32_t>::max();

  struct Edge {
    NodeId to;
    State label;
  };

  Vfsm();  // the empty machine: a start node and nothing else (accepts nothing)

  // Builds the machine of a set of paths (each a sequence of states; empty
  // paths are ignored). Paths are used as given: call most_general_paths()
  // first to keep only the most general.
  static Vfsm from_paths(const std::vector<Pmts>& paths);

  // What the demonstrations did at each stage, beyond the labels: each of
  // `traces` (lifted, one state per step) is tracked through the machine,
  // every step is credited to its stage — the active non-terminal node
  // nearest to acceptance (the start when no other is active) — and a node
  // keeps its number of steps and, per proposition, the share of them it
  // held in. "On the way to the place the agent's distance to it mostly
  // decreases; it never touches the enemy." The planner reads them
  // (VerbMdp); recognition ignores them. Replaces any stats held before.
  struct StageStats {
    std::int64_t steps = 0;
    std::vector<std::pair<PropId, double>> share;  // by id; only shares > 0
    // The share of p (0 when never held).
    double of(PropId p) const;
  };
  Vfsm with_stage_stats(const std::vector<Pmts>& traces) const;
  // The contact orders of `traces` (lifted, one state per step): the pairs
  // (a, b) of Collision propositions between two distinct arguments, both
  // held somewhere in every trace, where a first holds strictly before b
  // first holds in every trace — "the waypoint before the place", "the
  // leader at the place before the agent". With fewer than two traces none
  // (one demonstration orders everything it does by chance). The planner
  // reads b before a as a violation; recognition ignores them.
  Vfsm with_contact_orders(const std::vector<Pmts>& traces, const SymbolTable& symbols) const;
  const std::vector<std::pair<PropId, PropId>>& contact_orders() const { return orders_; }
  const StageStats& stage_stats(NodeId n) const { return stages_[n]; }
  bool has_stage_stats() const;

  std::size_t node_count() const { return out_.size(); }
  std::size_t edge_count() const;
  const std::vector<Edge>& out_edges(NodeId n) const { return out_[n]; }
  // The labels of the edges into n (its self-loops); empty for the start.
  const std::vector<State>& in_labels(NodeId n) const { return in_labels_[n]; }
  bool is_terminal(NodeId n) const { return terminal_[n] != 0; }
  bool empty() const { return out_[kStart].empty(); }
  // Shortest number of edges from n to a terminal, kUnreachable if none.
  std::int32_t distance_to_accept(NodeId n) const { return dist_[n]; }
  // Number of edges on the longest path from the start to a terminal.
  std::int32_t depth() const { return depth_; }

  // {"format":"verbd.vfsm/1","nodes":N,"terminal":[...],
  //  "edges":[{"from","to","label":[props…]}]} and, when learned,
  //  "stages":[{"node","steps","share":{prop: share,…}}] and
  //  "before":[[a, b],…] (both optional on input).
  nlohmann::json to_json(const SymbolTable& symbols) const;
  // (Both in vfsm_json.cpp.) from_json errors, naming the field, on a wrong
  // format, node ids out of range, a cycle, or a share outside (0, 1];
  // proposition names are interned into `symbols`. Graphviz DOT of a
  // machine: core/learn/vfsm_dot.h.
  static Result<Vfsm> from_json(const nlohmann::json& j, SymbolTable& symbols);

 private:
  void finish();  // computes in-labels, distances, depth

  std::vector<std::vector<Edge>> out_;
  std::vector<std::vector<State>> in_labels_;
  std::vector<std::uint8_t> terminal_;
  std::vector<std::int32_t> dist_;
  std::vector<StageStats> stages_;
  std::vector<std::pair<PropId, PropId>> orders_;
  std::int32_t depth_ = 0;
};

// A contact: `Collision(a,b)` between two distinct arguments. Returns the
// parsed proposition for a contact, nullopt for anything else. The contact
// orders (Vfsm::with_contact_orders) and the planner's forbidden contacts
// (VerbMdp) are both about these.
std::optional<Proposition> as_contact(std::string_view name);

// True when B is shorter than A and some contiguous window of A is, state by
// state, a superset of B.
bool path_contains(const Pmts& a, const Pmts& b);

// Adds `path` to the most general set: it is dropped when it contains a
// stored path (or equals one); otherwise the stored paths that contain it are
// removed and it is added.
void add_most_general(std::vector<Pmts>& stored, Pmts path);

// The core-path learner over labelled traces (each collapsed first).
Vfsm learn_core_vfsm(const std::vector<Pmts>& traces);

// One positive trace for the signature learner: its fluents and length.
struct FluentTrace {
  std::vector<Fluent> fluents;
  std::int32_t length = 0;
};

// How a token's share of the traces is counted.
enum class TokenSupport : std::uint8_t {
  // The number of traces that hold the token, less the tokens that relate a
  // symmetric relation to its own twin ("(Collision(a,b) equals
  // Collision(b,a))": true of every proposition in every trace, it would keep
  // everything). The default: "seen in a fraction p of the traces" taken
  // literally.
  kTraces,
  // The token's weight in the signature (the paper's): alignment can split
  // one token's occurrences over several signature rows, so a token every
  // trace holds may fall under the threshold in some of them.
  kSignatureWeight,
};

struct SignatureVfsmOptions {
  double fraction = 0.8;  // keep tokens seen in >= fraction of the traces
  TokenSupport support = TokenSupport::kTraces;
  // Each trace is first cut at the first step where its outcome holds (the
  // contacts at least `fraction` of the traces end with). After pruning,
  // while the generalized traces still disagree (more than one most general
  // path), drop the least stable proposition (most fluents per trace: the
  // ones that flicker), never an outcome contact, keeping at least one path
  // per trace (with `generalize` and an outcome, see below, every
  // non-contact goes). Off: the paper's learner, whose every generalized
  // trace is its own path.
  bool consistent = true;
  // Close each stage over the machine's contacts: the label of a stage also
  // says which of the machine's Collision propositions must NOT hold
  // (negated literals, core/qual/state.h) — "the leader at the place and the
  // agent not yet" — so a later stage's state no longer satisfies an earlier
  // stage (superset matching would let "both at the place" start follow's
  // first stage). A last stage that is the outcome alone stays open: the
  // verb is done when it holds, whatever else touches then. Off: labels
  // list only what holds (the paper's).
  bool closed = true;
  // Generalize toward recall, for a positive machine: traces that have an
  // outcome keep only their contacts (the spatial relations between them —
  // which way the agent faced, from which side it came — are incidental
  // even when the demonstrations happen to agree on them), and a path's
  // last stage is the outcome alone. Off
  // for a negative machine, which must stay as specific as the mistakes it
  // saw: a go_via violation (touching the place before the waypoint) learned
  // as "touch the place" forbade every later robot the place.
  bool generalize = true;
  SequenceOptions sequence;
};

struct SignatureVfsm {
  Vfsm machine;
  double fraction_used = 0;  // lower than asked when pruning left nothing
  std::string note;          // says so, for the model's metadata
  std::vector<Pmts> paths;   // the generalized traces the machine was built from
};

// The signature-pruned learner. Falls back to lower fractions (halving down
// to keeping every token seen at least once) when the asked fraction leaves
// no fluent; with no positive trace the machine is empty.
SignatureVfsm learn_signature_vfsm(const std::vector<FluentTrace>& traces,
                                   const SymbolTable& symbols,
                                   const SignatureVfsmOptions& options = {});

}  // namespace verbd
