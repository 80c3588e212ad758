#include "storage/codecs.h"

#include <chrono>
#include <cstdio>
#include <ctime>

#include <nlohmann/json.hpp>

namespace verbd::storage {

std::string relational_to_json(const RelationalTrace& trace) {
  nlohmann::json fl = nlohmann::json::array();
  for (const auto& f : trace.fluents) fl.push_back(nlohmann::json::array({f.prop, f.start, f.end}));
  return nlohmann::json{{"length", trace.length}, {"fluents", std::move(fl)}}.dump();
}

Result<RelationalTrace> relational_from_json(const std::string& text) {
  auto j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object() || !j.contains("length") || !j.contains("fluents") ||
      !j["length"].is_number_integer() || !j["fluents"].is_array()) {
    return Error{"stored relational trace is not {length, fluents}", "relational"};
  }
  RelationalTrace t;
  t.length = j["length"].get<std::int32_t>();
  t.fluents.reserve(j["fluents"].size());
  for (const auto& f : j["fluents"]) {
    if (!f.is_array() || f.size() != 3 || !f[0].is_string() || !f[1].is_number_integer() ||
        !f[2].is_number_integer()) {
      return Error{"stored fluent is not [prop, start, end]", "relational.fluents"};
    }
    t.fluents.push_back({f[0].get<std::string>(), f[1].get<std::int32_t>(), f[2].get<std::int32_t>()});
  }
  return t;
}

std::string roles_json(const std::vector<std::string>& roles) { return nlohmann::json(roles).dump(); }

std::vector<std::string> parse_roles(const std::string& text) {
  auto j = nlohmann::json::parse(text, nullptr, false);
  std::vector<std::string> roles;
  if (j.is_array())
    for (const auto& r : j)
      if (r.is_string()) roles.push_back(r.get<std::string>());
  return roles;
}

std::string binding_json(const RoleBinding& b) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& [role, object] : b) j.push_back(nlohmann::json::array({role, object}));
  return j.dump();
}

RoleBinding parse_binding(const std::string& text) {
  auto j = nlohmann::json::parse(text, nullptr, false);
  RoleBinding b;
  if (j.is_array())
    for (const auto& p : j)
      if (p.is_array() && p.size() == 2 && p[0].is_string() && p[1].is_string())
        b.emplace_back(p[0].get<std::string>(), p[1].get<std::string>());
  return b;
}

std::string ids_json(const std::vector<std::int64_t>& ids) { return nlohmann::json(ids).dump(); }

std::vector<std::int64_t> parse_ids(const std::string& text) {
  auto j = nlohmann::json::parse(text, nullptr, false);
  std::vector<std::int64_t> ids;
  if (j.is_array())
    for (const auto& id : j)
      if (id.is_number_integer()) ids.push_back(id.get<std::int64_t>());
  return ids;
}

std::string now_rfc3339() { return rfc3339(std::chrono::system_clock::now()); }

std::string rfc3339(std::chrono::system_clock::time_point now) {
  const auto t = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03dZ", buf, static_cast<int>(ms));
  return out;
}

}  // namespace verbd::storage
