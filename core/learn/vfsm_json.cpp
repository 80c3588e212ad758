// The Verb FSM's JSON codec, "verbd.vfsm/1" (see Vfsm::to_json). Input from
// outside is checked: node ids in range, shares in (0, 1], no cycles.
#include <algorithm>
#include <nlohmann/json.hpp>

#include "core/learn/json_integer.h"
#include "core/learn/vfsm.h"

namespace verbd {

nlohmann::json Vfsm::to_json(const SymbolTable& symbols) const {
  nlohmann::json edges = nlohmann::json::array();
  std::vector<NodeId> terminals;
  for (NodeId a = 0; a < out_.size(); ++a) {
    if (terminal_[a]) terminals.push_back(a);
    for (const Edge& e : out_[a]) {
      std::vector<std::string> label;
      for (PropId p : e.label.props()) label.push_back(literal_name(symbols, p));
      std::sort(label.begin(), label.end());
      edges.push_back({{"from", a}, {"to", e.to}, {"label", label}});
    }
  }
  nlohmann::json j = {{"format", "verbd.vfsm/1"},
                      {"nodes", out_.size()},
                      {"terminal", terminals},
                      {"edges", std::move(edges)}};
  if (has_stage_stats()) {
    nlohmann::json stages = nlohmann::json::array();
    for (NodeId a = 0; a < stages_.size(); ++a) {
      if (stages_[a].steps == 0) continue;
      nlohmann::json share = nlohmann::json::object();
      for (const auto& [p, v] : stages_[a].share) share[symbols.name(p)] = v;
      stages.push_back({{"node", a}, {"steps", stages_[a].steps}, {"share", std::move(share)}});
    }
    j["stages"] = std::move(stages);
  }
  if (!orders_.empty()) {
    nlohmann::json before = nlohmann::json::array();
    for (const auto& [a, b] : orders_) before.push_back({symbols.name(a), symbols.name(b)});
    j["before"] = std::move(before);
  }
  return j;
}

Result<Vfsm> Vfsm::from_json(const nlohmann::json& j, SymbolTable& symbols) {
  try {
    if (!j.is_object() || j.value("format", "") != "verbd.vfsm/1") {
      return Error{"expected an object with \"format\": \"verbd.vfsm/1\"", "format"};
    }
    const auto n = json_integer<std::size_t>(j.at("nodes"));
    if (n < 1 || n > (std::size_t{1} << 24)) return Error{"must be between 1 and 2^24", "nodes"};
    Vfsm m;
    m.out_.assign(n, {});
    m.terminal_.assign(n, 0);
    for (const auto& terminal : json_array(j.at("terminal"))) {
      const auto t = json_integer<std::size_t>(terminal);
      if (t >= n) return Error{"node " + std::to_string(t) + " out of range", "terminal"};
      m.terminal_[t] = 1;
    }
    const auto& edges = j.at("edges");
    for (std::size_t k = 0; k < edges.size(); ++k) {
      const auto from = json_integer<std::size_t>(edges[k].at("from"));
      const auto to = json_integer<std::size_t>(edges[k].at("to"));
      if (from >= n || to >= n) return Error{"node out of range", "edges[" + std::to_string(k) + "]"};
      std::vector<PropId> label;
      for (const auto& p : edges[k].at("label")) label.push_back(intern_literal(symbols, p.get<std::string>()));
      m.out_[from].push_back({static_cast<NodeId>(to), State(std::move(label))});
    }
    // Reject cycles: every search assumes none, and a cyclic machine from
    // outside must not make one loop.
    std::vector<std::int32_t> indeg(n, 0);
    for (const auto& out : m.out_) {
      for (const Edge& e : out) ++indeg[e.to];
    }
    std::vector<NodeId> ready;
    for (NodeId a = 0; a < n; ++a) {
      if (indeg[a] == 0) ready.push_back(a);
    }
    std::size_t seen = 0;
    while (!ready.empty()) {
      const NodeId a = ready.back();
      ready.pop_back();
      ++seen;
      for (const Edge& e : m.out_[a]) {
        if (--indeg[e.to] == 0) ready.push_back(e.to);
      }
    }
    if (seen != n) return Error{"the machine has a cycle", "edges"};
    m.finish();
    if (j.contains("before")) {
      for (const auto& pair : j.at("before")) {
        if (!pair.is_array() || pair.size() != 2) return Error{"each entry must be a pair [a, b]", "before"};
        m.orders_.emplace_back(symbols.intern(pair[0].get<std::string>()), symbols.intern(pair[1].get<std::string>()));
      }
    }
    if (j.contains("stages")) {
      const auto& stages = j.at("stages");
      for (std::size_t k = 0; k < stages.size(); ++k) {
        const std::string where = "stages[" + std::to_string(k) + "]";
        const auto node = json_integer<std::size_t>(stages[k].at("node"));
        if (node >= n) return Error{"node out of range", where};
        StageStats& st = m.stages_[node];
        st.steps = json_integer<std::int64_t>(stages[k].at("steps"));
        if (st.steps < 0) return Error{"steps must not be negative", where};
        st.share.clear();
        for (const auto& [name, v] : stages[k].at("share").items()) {
          const double x = v.get<double>();
          if (!(x > 0 && x <= 1)) return Error{"a share must be in (0, 1]", where + ".share." + name};
          st.share.emplace_back(symbols.intern(name), x);
        }
        std::sort(st.share.begin(), st.share.end());
      }
    }
    return m;
  } catch (const nlohmann::json::exception& e) {
    return Error{std::string("malformed VFSM JSON: ") + e.what(), ""};
  }
}

}  // namespace verbd
