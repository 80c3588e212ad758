// Recognition with Verb FSMs (DESIGN.md §1): if and when a verb happened in a
// trace, and which objects did it.
//
// Tracking semantics, per machine: the active node set starts at the start
// node, which stays active at every step (a verb can begin at any time). At
// each step, an out-edge of an active node fires when the state is a superset
// of its label, activating its target; an active inner node stays active
// while one of its in-edges' labels still holds (its self-loop). Each active
// node carries the step at which its run left the start node — the earliest,
// when several runs meet, so an occurrence spans from the first step of its
// first stage.
// Per step: when the negative machine's terminal becomes active, a violation
// {start, step} is reported; when the positive machine's terminal becomes
// active and the negative's is not active, an occurrence {start, step} is.
// A terminal loops on its in-label like any node: while the outcome goes on
// holding (the agent stays at the place) it stays active and nothing more
// is reported. A completed run (accepted, violated or rejected) ends every
// other run of that machine that began at or before it, so occurrences do
// not overlap.
//
// StreamingRecognizer costs, per state, the edges of the start and of the
// active nodes (at most the machine's size), independent of the trace
// length: it compiles both machines once (compiled_vfsm.h), encodes each
// state as a bitset over their labels' propositions, visits only the start
// and the active nodes and tests a label in a few word operations; a state
// that repeats the previous one after a step that changed nothing is
// skipped (it cannot change anything). It holds only the active runs and
// the two encoded states, so a copy costs those, not the machines (its step
// scratch is not copied). It keeps pointers to the machines, which must
// outlive it; copies share the compiled form. It is not thread-safe (one per
// stream). The free functions are thread-safe.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/learn/vfsm.h"
#include "core/qual/proposition.h"
#include "core/qual/state.h"
#include "core/recognize/compiled_vfsm.h"

namespace verbd {

struct Occurrence {
  std::int64_t start = 0;  // step at which the accepting run left the start node
  std::int64_t end = 0;    // step at which it reached the terminal
  friend bool operator==(const Occurrence&, const Occurrence&) = default;
};

struct RecognitionEvent {
  enum class Kind { kStarted, kProgress, kAccepted, kViolated };
  Kind kind = Kind::kStarted;
  std::int64_t step = 0;
  std::int64_t start = 0;        // the run's start (accepted, violated, started)
  std::int32_t stage = 0;        // progress: edges taken by the most advanced run
  std::int32_t stages = 0;       // progress: the machine's depth
  std::int32_t distance = 0;     // progress: edges left to acceptance
  friend bool operator==(const RecognitionEvent&, const RecognitionEvent&) = default;
};

std::string_view event_name(RecognitionEvent::Kind k);  // "started", "progress", …

struct Recognition;

class StreamingRecognizer {
 public:
  // The machines in their compiled form (immutable): built once per pair of
  // machines and shared by every recognizer of them — compiling costs the
  // machines' size (edges and label propositions), which a recognizer per
  // binding would otherwise pay again for each of thousands of bindings.
  struct Program {
    LabelAlphabet alphabet;  // the union of both machines' labels
    CompiledVfsm positive, negative;
  };
  // `negative` may be null (no violation machine).
  static std::shared_ptr<const Program> compile(const Vfsm* positive, const Vfsm* negative);
  // The bytes one recognizer of `program` holds at most (its runs, at most
  // one per node of both machines; what a step's edges propose, at most one
  // per node and edge; its encoded states): what a caller holding many of
  // them (a stream) counts.
  static std::size_t state_bytes(const Program& program);
  // The work every state costs a recognizer of `program`, whatever runs it
  // holds: encoding the state (the alphabet's words) and testing the start's
  // edges, of both machines. What bounds a trace's recognition beyond its
  // size is steps times this.
  static std::size_t step_work(const Program& program);

  // `negative` may be null (no violation machine).
  StreamingRecognizer(const Vfsm* positive, const Vfsm* negative);
  // With `program` compiled from these machines (compile()); null: compiles them.
  StreamingRecognizer(std::shared_ptr<const Program> program, const Vfsm* positive, const Vfsm* negative);

  // Feeds the next state; appends the events it caused to `events`.
  void push(const State& state, std::vector<RecognitionEvent>& events);
  // Execution only, in place of the first push(): also makes active every
  // positive stage (not the terminal) that an edge with a non-empty label
  // enters and that label holds in `state` — the verb is already under way
  // when the episode starts (follow's leader starts at the place). Such runs
  // start at step 0. Recognition never calls it: there a verb begins at the
  // start node.
  void push_under_way(const State& state, std::vector<RecognitionEvent>& events);

  std::int64_t steps() const { return step_; }
  // h(node set): the fewest edges from an active positive node to acceptance;
  // Vfsm::kUnreachable when none can reach it or the negative machine has
  // just reached its terminal.
  std::int32_t heuristic() const;
  // The active positive and negative node sets (sorted), e.g. to key a
  // planner's tree on.
  std::vector<NodeId> positive_nodes() const { return active_nodes(pos_); }
  std::vector<NodeId> negative_nodes() const { return active_nodes(neg_); }
  bool violated_now() const { return violated_now_; }
  bool accepted_now() const { return accepted_now_; }

 private:
  // Offline recognition reads only acceptances and violations: it turns the
  // progress events (and their per-step cost) off.
  friend Recognition recognize(const Pmts& trace, const Vfsm& positive, const Vfsm* negative,
                               std::shared_ptr<const Program> program);
  bool progress_ = true;

  // A node other than the start that a run has reached, with that run's
  // start step.
  struct Run {
    NodeId node;
    std::int64_t start;
    friend bool operator==(const Run&, const Run&) = default;
  };
  // The runs one step's edges propose, before the earliest per node is
  // kept: scratch, not state, so a copy starts without it.
  struct Proposals {
    std::vector<Run> runs;
    Proposals() = default;
    Proposals(const Proposals&) {}
    Proposals& operator=(const Proposals&) { return *this; }
  };
  // A machine's runs are kept sparse: only its active nodes, so a copy (the
  // planner copies a recognizer at every simulated step) costs the active
  // runs, not the machine's size.
  struct Track {
    const Vfsm* machine = nullptr;
    const CompiledVfsm* compiled = nullptr;  // in program_
    std::vector<Run> runs;                   // by node, ascending
    Proposals proposed;
  };
  static void init(Track& t, const Vfsm* m, const CompiledVfsm* c);
  static bool advance(Track& t, const std::uint64_t* bits, std::int64_t step, bool& started, bool& changed,
                      const std::vector<NodeId>* under_way = nullptr);
  static std::vector<NodeId> active_nodes(const Track& t);
  // Ends the runs that started at or before `step` (an occurrence was
  // found: its runs are used up), except the terminal's: it stays active
  // while its in-label holds, and an outcome that goes on holding (the
  // agent still at the place) is the same occurrence, not one per step.
  static void end_runs_until(Track& t, std::int64_t step);
  // push(), also starting runs at the positive stages `under_way` (may be null).
  void push_from(const State& state, std::vector<RecognitionEvent>& events, const std::vector<NodeId>* under_way);

  std::shared_ptr<const Program> program_;
  Track pos_, neg_;
  std::vector<std::uint64_t> bits_, last_bits_;  // this and the last state, encoded
  // The last step changed no run and reached no terminal: a repeat of its
  // state changes nothing either (see push()).
  bool settled_ = false;
  std::int64_t step_ = 0;
  std::int32_t last_stage_ = 0;
  std::int32_t last_distance_ = -1;
  bool violated_now_ = false;
  bool accepted_now_ = false;
};

struct Recognition {
  std::vector<Occurrence> occurrences;
  std::vector<Occurrence> violations;  // {start, step}
};

// Offline recognition of a whole trace (uncollapsed steps).
// `program`, when given, compiled from these machines (StreamingRecognizer::compile).
Recognition recognize(const Pmts& trace, const Vfsm& positive, const Vfsm* negative,
                      std::shared_ptr<const StreamingRecognizer::Program> program = nullptr);

// The trace with every proposition lifted under `binding` (object → role),
// interned into `symbols`.
Pmts lift_trace(const Pmts& trace, const RoleBinding& binding, SymbolTable& symbols);

}  // namespace verbd
