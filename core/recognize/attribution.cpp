#include "core/recognize/attribution.h"

namespace verbd {

namespace {

// Adds to `out` the lifted propositions a machine's labels name and its
// demonstrations held at each stage.
void add_seen(const Vfsm& m, const SymbolTable& symbols, std::set<std::string>& out) {
  for (NodeId n = 0; n < m.node_count(); ++n) {
    for (const auto& [p, share] : m.stage_stats(n).share) out.insert(symbols.name(p));
    for (const auto& e : m.out_edges(n)) {
      for (PropId l : e.label.props()) out.insert(symbols.name(proposition_of(l)));
    }
  }
}

}  // namespace

RoleFit::RoleFit(std::vector<std::string> roles, const Vfsm& positive, const Vfsm& negative,
                 const SymbolTable& symbols)
    : roles_(std::move(roles)) {
  if (!positive.has_stage_stats()) return;
  add_seen(positive, symbols, seen_);
  if (!seen_.empty()) add_seen(negative, symbols, seen_);
}

bool RoleFit::unseen(const std::string& lifted) const {
  if (seen_.empty() || seen_.count(lifted)) return false;
  auto p = parse_proposition(lifted);
  return p && !p->args.empty() && std::all_of(p->args.begin(), p->args.end(), [&](const std::string& a) {
           return std::find(roles_.begin(), roles_.end(), a) != roles_.end();
         });
}

std::vector<std::string> bound_objects(const RoleBinding& b) {
  std::vector<std::string> out;
  for (const auto& [role, object] : b) out.push_back(object);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace verbd
