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

CompiledVfsm::CompiledVfsm(const Vfsm& m, const LabelAlphabet& alphabet) : words_(alphabet.words()) {
  const std::size_t n = m.node_count();
  // Distinct labels, numbered in order of first appearance.
  std::map<std::vector<PropId>, std::uint32_t> index;
  auto label_of = [&](const State& s) {
    auto [it, added] = index.emplace(s.props(), static_cast<std::uint32_t>(label_count_));
    if (added) {
      ++label_count_;
      labels_.resize(label_count_ * words_, 0);
      negated_.resize(label_count_ * words_, 0);
      std::uint64_t* w = labels_.data() + it->second * words_;
      std::uint64_t* neg = negated_.data() + it->second * words_;
      for (PropId literal : s.props()) {
        const std::int32_t b = alphabet.bit(proposition_of(literal));
        assert(b >= 0 && "the alphabet must include the machine's labels");
        if (b < 0) continue;
        (is_negated(literal) ? neg : w)[static_cast<std::size_t>(b) >> 6] |= std::uint64_t{1} << (b & 63);
      }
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
