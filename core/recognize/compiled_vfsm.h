// CompiledVfsm: a Verb FSM in the form recognition steps over. A Vfsm keeps
// its edge labels as sorted proposition vectors, so testing "the state is a
// superset of the label" is a merge per edge per step. Here the propositions
// the labels mention form a small alphabet (LabelAlphabet, numbered 0..n-1);
// a state is encoded once per step as a bitset over it, and every distinct
// label keeps only the words of that bitset it has bits in (with their
// masks), so a label test is an AND-NOT per such word (one for up to 64
// propositions) and a machine's compiled size is its labels' size, not
// labels x alphabet words (a chain of 50 000 one-proposition stages would be
// 625 MB as full bitsets). Equal labels are stored once. Nodes,
// edges and self-loops are flat arrays indexed by node (no allocation while
// stepping).
//
// The semantics are the Vfsm's: a label holds when every one of its
// propositions is in the state and none of its negated literals' is
// (State::satisfies); the alphabet numbers the propositions the labels
// mention, negated or not. Propositions outside the alphabet are in no
// label, so dropping them when encoding changes nothing.
//
// Both types are immutable values after construction: share them freely
// between threads. A CompiledVfsm refers to nothing (it copies what it
// needs from the Vfsm and the alphabet). The alphabet it is compiled with
// must include the machine's labels (build it from the machine, or from the
// machine and others: one encoding then serves all of them) and must be the
// one that encodes the states given to holds().
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/learn/vfsm.h"
#include "core/qual/state.h"

namespace verbd {

class LabelAlphabet {
 public:
  LabelAlphabet() = default;  // empty: every state encodes to no bits
  // The union of the propositions in the labels of `machines` (nulls skipped),
  // numbered in increasing PropId order.
  explicit LabelAlphabet(std::initializer_list<const Vfsm*> machines);

  std::size_t size() const { return size_; }
  // 64-bit words per encoded state (0 for the empty alphabet).
  std::size_t words() const { return (size_ + 63) / 64; }
  // The bit of `p`, or -1 when no label mentions it.
  std::int32_t bit(PropId p) const { return p < bit_.size() ? bit_[p] : -1; }
  // Writes the bitset of `s` into `bits` (words() words).
  void encode(const State& s, std::uint64_t* bits) const;

 private:
  std::vector<std::int32_t> bit_;  // by PropId, up to the largest one mentioned
  // By PropId as bit_: the word of the bit and its mask (0 when absent), so
  // that encoding does not branch on membership.
  std::vector<std::uint32_t> word_;
  std::vector<std::uint64_t> mask_;
  std::size_t size_ = 0;
};

class CompiledVfsm {
 public:
  struct Edge {
    std::uint32_t label;  // index of a distinct label
    NodeId to;
  };

  CompiledVfsm() = default;  // no machine: no nodes
  CompiledVfsm(const Vfsm& machine, const LabelAlphabet& alphabet);

  std::size_t node_count() const { return terminal_.size(); }
  std::size_t edge_count() const { return out_.size(); }
  std::size_t label_count() const { return label_count_; }
  // Whether distinct label l holds in the encoded state `bits`
  // (alphabet.words() words).
  bool holds(std::uint32_t l, const std::uint64_t* bits) const {
    std::uint64_t wrong = 0;
    for (std::uint32_t k = label_begin_[l]; k < label_begin_[l + 1]; ++k) {
      const LabelWord& w = label_words_[k];
      wrong |= (w.must & ~bits[w.word]) | (w.must_not & bits[w.word]);
    }
    return wrong == 0;
  }

  std::span<const Edge> out_edges(NodeId n) const {
    return {out_.data() + out_begin_[n], out_.data() + out_begin_[n + 1]};
  }
  // The distinct labels of the edges into n (its self-loops).
  std::span<const std::uint32_t> in_labels(NodeId n) const {
    return {in_.data() + in_begin_[n], in_.data() + in_begin_[n + 1]};
  }
  bool is_terminal(NodeId n) const { return terminal_[n] != 0; }
  // Edges from the start on a shortest path (breadth-first), -1 if unreachable.
  std::int32_t level(NodeId n) const { return level_[n]; }

 private:
  // One word of a label's bitset that has bits: what must hold in it, what
  // must not (negated literals).
  struct LabelWord {
    std::uint32_t word;
    std::uint64_t must, must_not;
  };
  std::size_t label_count_ = 0;
  std::vector<LabelWord> label_words_;     // label by label, words ascending
  std::vector<std::uint32_t> label_begin_;  // label_count_ + 1 offsets into label_words_
  std::vector<std::uint32_t> out_begin_, in_begin_;  // node_count + 1 offsets
  std::vector<Edge> out_;
  std::vector<std::uint32_t> in_;
  std::vector<std::uint8_t> terminal_;
  std::vector<std::int32_t> level_;
};

}  // namespace verbd
