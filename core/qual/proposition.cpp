#include "core/qual/proposition.h"

#include <algorithm>

namespace verbd {

std::string Proposition::str() const {
  std::string out = relation + "(";
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (i) out += ',';
    out += args[i];
  }
  return out + ")";
}

Result<Proposition> parse_proposition(std::string_view text) {
  auto open = text.find('(');
  if (open == std::string_view::npos) {
    return Error{"expected Rel(arg,...): no '(' in '" + std::string(text) + "'", ""};
  }
  if (open == 0) return Error{"expected Rel(arg,...): empty relation name", ""};
  if (text.back() != ')') {
    return Error{"expected Rel(arg,...): missing ')' at the end of '" + std::string(text) + "'",
                 ""};
  }
  Proposition p;
  p.relation = std::string(text.substr(0, open));
  if (p.relation.find_first_of("() ,") != std::string::npos) {
    return Error{"relation name '" + p.relation + "' contains '(', ')', ',' or a space", ""};
  }
  std::string_view inner = text.substr(open + 1, text.size() - open - 2);
  if (inner.find_first_of("()") != std::string_view::npos) {
    return Error{"nested parentheses in the arguments of '" + std::string(text) + "'", ""};
  }
  if (inner.empty()) return p;  // Rel()
  std::size_t start = 0;
  while (true) {
    auto comma = inner.find(',', start);
    p.args.emplace_back(inner.substr(start, comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return p;
}

Status check_roles_of(const std::string& verb, const std::vector<std::string>& roles, const RoleBinding& binding) {
  for (const auto& [role, object] : binding) {
    if (std::find(roles.begin(), roles.end(), role) != roles.end()) continue;
    std::string list;
    for (const auto& r : roles) list += (list.empty() ? "" : ", ") + r;
    return Error{ErrorCode::kInvalid, "'" + role + "' is not a role of verb '" + verb + "' (roles: " + list + ")",
                 "binding." + role};
  }
  return Status::Ok();
}

Status validate_binding(const RoleBinding& binding) {
  for (std::size_t i = 0; i < binding.size(); ++i) {
    const auto& [role, object] = binding[i];
    const std::string where = role.empty() ? "binding[" + std::to_string(i) + "]" : "binding." + role;
    if (role.empty()) return Error{"empty role name", where};
    if (object.empty()) return Error{"role '" + role + "' is bound to an empty object name", where};
    for (std::size_t j = 0; j < i; ++j) {
      if (binding[j].first == role) return Error{"role '" + role + "' is bound twice", where};
      if (binding[j].second == object) {
        return Error{"object '" + object + "' is bound to both '" + binding[j].first + "' and '" +
                         role + "'",
                     where};
      }
    }
  }
  return Status::Ok();
}

namespace {
std::string rename_args(std::string_view text, const RoleBinding& binding, bool lift) {
  auto parsed = parse_proposition(text);
  if (!parsed) return std::string(text);
  Proposition p = std::move(parsed).value();
  for (auto& arg : p.args) {
    for (const auto& [role, object] : binding) {
      if (arg == (lift ? object : role)) {
        arg = lift ? role : object;
        break;
      }
    }
  }
  return p.str();
}
}  // namespace

std::string lift_proposition(std::string_view text, const RoleBinding& binding) {
  return rename_args(text, binding, true);
}

std::string ground_proposition(std::string_view text, const RoleBinding& binding) {
  return rename_args(text, binding, false);
}

}  // namespace verbd
