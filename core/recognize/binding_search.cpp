#include "core/recognize/binding_search.h"

#include <algorithm>
#include <cstdint>

namespace verbd {

namespace {

// The full bindings of one verb's roles (see search_bindings).
Result<std::vector<RoleBinding>> complete_bindings(const VerbRoles& verb, const RoleBinding& given,
                                                   const std::set<std::string>& objects, std::size_t limit) {
  auto given_of = [&](const std::string& role) {
    return std::find_if(given.begin(), given.end(), [&](const auto& p) { return p.first == role; });
  };
  std::vector<std::string> free_roles;
  std::set<std::string> used;
  for (const auto& r : verb.roles) {
    auto it = given_of(r);
    if (it != given.end()) {
      used.insert(it->second);
    } else {
      free_roles.push_back(r);
    }
  }
  std::vector<std::string> avail;
  for (const auto& o : objects)
    if (!used.count(o)) avail.push_back(o);
  if (free_roles.size() > avail.size()) return std::vector<RoleBinding>{};  // cannot be bound (yet)
  std::vector<RoleBinding> cands{RoleBinding{}};
  if (!free_roles.empty()) {
    auto c = candidate_bindings(free_roles, avail, limit);
    if (!c) return Error{"verb '" + verb.verb + "': " + c.error().message, "binding"};
    cands = std::move(c).value();
  }
  std::vector<RoleBinding> out;
  out.reserve(cands.size());
  for (const auto& cand : cands) {
    RoleBinding full;
    for (const auto& r : verb.roles) {
      if (auto f = given_of(r); f != given.end()) {
        full.push_back(*f);
        continue;
      }
      auto c = std::find_if(cand.begin(), cand.end(), [&](const auto& p) { return p.first == r; });
      if (c != cand.end()) full.push_back(*c);
    }
    out.push_back(std::move(full));
  }
  return out;
}

}  // namespace

void add_objects(const std::vector<std::string>& names, std::set<std::string>& objects) {
  for (const auto& n : names) {
    auto p = parse_proposition(n);
    if (!p) continue;
    for (auto& a : p.value().args) objects.insert(std::move(a));
  }
}

Result<std::vector<RoleBinding>> candidate_bindings(const std::vector<std::string>& roles,
                                                    const std::vector<std::string>& objects,
                                                    std::size_t limit) {
  // Count first: n!/(n-r)! assignments.
  if (roles.size() > objects.size()) {
    return Error{"the trace mentions " + std::to_string(objects.size()) + " objects, fewer than the " +
                     std::to_string(roles.size()) + " roles",
                 "binding"};
  }
  double count = 1;
  for (std::size_t k = 0; k < roles.size(); ++k) count *= static_cast<double>(objects.size() - k);
  if (count > static_cast<double>(limit)) {
    return Error{"binding search would try " + std::to_string(static_cast<long long>(count)) +
                     " assignments of " + std::to_string(objects.size()) + " objects to " +
                     std::to_string(roles.size()) + " roles (limit " + std::to_string(limit) +
                     "): give a binding for some roles",
                 "binding"};
  }
  std::vector<RoleBinding> out;
  RoleBinding cur;
  std::vector<std::uint8_t> used(objects.size(), 0);
  auto rec = [&](auto&& self, std::size_t r) -> void {
    if (r == roles.size()) {
      out.push_back(cur);
      return;
    }
    for (std::size_t o = 0; o < objects.size(); ++o) {
      if (used[o]) continue;
      used[o] = 1;
      cur.emplace_back(roles[r], objects[o]);
      self(self, r + 1);
      cur.pop_back();
      used[o] = 0;
    }
  };
  rec(rec, 0);
  return out;
}

Result<std::vector<std::vector<RoleBinding>>> search_bindings(const std::vector<VerbRoles>& verbs,
                                                              const RoleBinding& given,
                                                              const std::set<std::string>& objects,
                                                              std::size_t limit, std::string_view subject) {
  std::vector<std::vector<RoleBinding>> out;
  out.reserve(verbs.size());
  std::size_t total = 0;
  for (const auto& v : verbs) {
    auto bs = complete_bindings(v, given, objects, limit);
    if (!bs) return bs.error();
    total += bs->size();
    if (total > limit) {
      return Error{std::string(subject) + " more than " + std::to_string(limit) +
                       " (verb, binding) pairs: give a binding for some roles, or fewer verbs",
                   "binding"};
    }
    out.push_back(std::move(bs).value());
  }
  return out;
}

}  // namespace verbd
