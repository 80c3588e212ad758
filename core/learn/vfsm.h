// Verb FSMs (DESIGN.md §1): finite-state recognizers whose edges carry sets
// of propositions. An edge fires when the current state is a superset of its
// label; every inner node loops on itself while its in-edge's label holds.
//
// Learners:
//  - core paths: each labelled trace (a collapsed PMTS) is a path; only the
//    most general paths are kept (path A contains path B when B is shorter
//    and some contiguous window of A is, state by state, a superset of B).
//  - signature-pruned: the positive traces' signature keeps the Allen tokens
//    seen in at least a fraction p of them; each trace keeps only the fluents
//    of surviving tokens, is collapsed, and the machine is built from these
//    generalized traces as above.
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
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/learn/signature.h"
#include "core/qual/fluent.h"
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
  //  "edges":[{"from","to","label":[props…]}]}
  nlohmann::json to_json(const SymbolTable& symbols) const;
  static Result<Vfsm> from_json(const nlohmann::json& j, SymbolTable& symbols);
  // Graphviz DOT: edge labels are proposition sets; terminals are double
  // circles, drawn in `accept_color` (green for a positive machine, red for a
  // negative one).
  std::string to_dot(const SymbolTable& symbols, const std::string& name,
                     const std::string& accept_color) const;

 private:
  void finish();  // computes in-labels, distances, depth

  std::vector<std::vector<Edge>> out_;
  std::vector<std::vector<State>> in_labels_;
  std::vector<std::uint8_t> terminal_;
  std::vector<std::int32_t> dist_;
  std::int32_t depth_ = 0;
};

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

struct SignatureVfsmOptions {
  double fraction = 0.8;  // keep tokens seen in >= fraction of the traces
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
