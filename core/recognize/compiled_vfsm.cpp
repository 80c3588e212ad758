#include "core/recognize/compiled_vfsm.h"

#include <algorithm>
#include <cassert>
#include <map>

namespace verbd {

LabelAlphabet::LabelAlphabet(std::initializer_list<const Vfsm*> machines) {
  std::vector<PropId> props;
  for (const Vfsm* m : machines) {
    if (m == nullptr) continue;
    for (NodeId n = 0; n < m->node_count(); ++n) {
      for (const auto& e : m->out_edges(n)) {
        for (PropId literal : e.label.props()) props.push_back(proposition_of(literal));
      }
    }
  }
  std::sort(props.begin(), props.end());
  props.erase(std::unique(props.begin(), props.end()), props.end());
  size_ = props.size();
  if (props.empty()) return;
  bit_.assign(static_cast<std::size_t>(props.back()) + 1, -1);
  word_.assign(bit_.size(), 0);
  mask_.assign(bit_.size(), 0);
  for (std::size_t k = 0; k < props.size(); ++k) {
    bit_[props[k]] = static_cast<std::int32_t>(k);
    word_[props[k]] = static_cast<std::uint32_t>(k >> 6);
    mask_[props[k]] = std::uint64_t{1} << (k & 63);
  }
}

void LabelAlphabet::encode(const State& s, std::uint64_t* bits) const {
  const std::size_t w = words();
  std::fill(bits, bits + w, std::uint64_t{0});
  const std::size_t limit = mask_.size();
  for (PropId p : s.props()) {
    // Sorted ids: past the largest mentioned one, nothing more can match.
    if (p >= limit) break;
    bits[word_[p]] |= mask_[p];
  }
}

CompiledVfsm::CompiledVfsm(const Vfsm& m, const LabelAlphabet& alphabet) {
  const std::size_t n = m.node_count();
  // Distinct labels, numbered in order of first appearance.
  std::map<std::vector<PropId>, std::uint32_t> index;
  label_begin_.push_back(0);
  std::map<std::uint32_t, LabelWord> words;  // the label being compiled, by word
  auto label_of = [&](const State& s) {
    auto [it, added] = index.emplace(s.props(), static_cast<std::uint32_t>(label_count_));
    if (added) {
      ++label_count_;
      words.clear();
      for (PropId literal : s.props()) {
        const std::int32_t b = alphabet.bit(proposition_of(literal));
        assert(b >= 0 && "the alphabet must include the machine's labels");
        if (b < 0) continue;
        const auto k = static_cast<std::uint32_t>(b) >> 6;
        LabelWord& w = words.try_emplace(k, LabelWord{k, 0, 0}).first->second;
        (is_negated(literal) ? w.must_not : w.must) |= std::uint64_t{1} << (b & 63);
      }
      for (const auto& [k, w] : words) label_words_.push_back(w);
      label_begin_.push_back(static_cast<std::uint32_t>(label_words_.size()));
    }
    return it->second;
  };
  std::vector<std::vector<std::uint32_t>> in(n);
  out_begin_.assign(n + 1, 0);
  for (NodeId a = 0; a < n; ++a) {
    out_begin_[a] = static_cast<std::uint32_t>(out_.size());
    for (const auto& e : m.out_edges(a)) {
      const std::uint32_t l = label_of(e.label);
      out_.push_back({l, e.to});
      in[e.to].push_back(l);
    }
  }
  out_begin_[n] = static_cast<std::uint32_t>(out_.size());
  in_begin_.assign(n + 1, 0);
  for (NodeId a = 0; a < n; ++a) {
    in_begin_[a] = static_cast<std::uint32_t>(in_.size());
    if (a == Vfsm::kStart) continue;  // the start has no self-loop
    auto& ls = in[a];
    std::sort(ls.begin(), ls.end());
    ls.erase(std::unique(ls.begin(), ls.end()), ls.end());
    in_.insert(in_.end(), ls.begin(), ls.end());
  }
  in_begin_[n] = static_cast<std::uint32_t>(in_.size());
  terminal_.resize(n);
  for (NodeId a = 0; a < n; ++a) terminal_[a] = m.is_terminal(a) ? 1 : 0;
  // Levels by breadth-first search from the start; visited once each.
  level_.assign(n, -1);
  if (n == 0) return;
  std::vector<NodeId> queue{Vfsm::kStart};
  level_[Vfsm::kStart] = 0;
  for (std::size_t k = 0; k < queue.size(); ++k) {
    for (const Edge& e : out_edges(queue[k])) {
      if (level_[e.to] < 0) {
        level_[e.to] = level_[queue[k]] + 1;
        queue.push_back(e.to);
      }
    }
  }
}

}  // namespace verbd
