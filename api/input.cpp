#include "api/input.h"

#include <httplib.h>

#include <algorithm>
#include <cctype>

#include "api/auth.h"

namespace verbd::api::input {

using nlohmann::json;

constexpr std::size_t kMaxJsonDepth = 64;

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

bool valid_token(const std::string& s, std::size_t max) {
  if (s.empty() || s.size() > max) return false;
  return std::all_of(s.begin(), s.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == ':';
  });
}

bool valid_name(const std::string& s) {
  if (s.empty() || s.size() > 64 || !std::isalpha(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '-' || c == '_' || c == '.';
  });
}

std::string media_type(const httplib::Request& req) {
  std::string ct = req.get_header_value("Content-Type");
  ct = ct.substr(0, ct.find(';'));
  while (!ct.empty() && ct.back() == ' ') ct.pop_back();
  std::transform(ct.begin(), ct.end(), ct.begin(), [](unsigned char c) { return std::tolower(c); });
  return ct;
}

bool is_json_type(const std::string& t) {
  // curl --data-binary sends form-urlencoded unless told otherwise: accept it
  // as JSON rather than fail a first session on a header.
  return t.empty() || t == "application/json" || (t.size() > 5 && t.ends_with("+json")) ||
         t == "application/x-www-form-urlencoded";
}

// Rejects nesting deeper than kMaxJsonDepth before parsing (a cheap scan
// that ignores brackets inside strings).
bool too_deep(const std::string& text) {
  std::size_t depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) return true;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return false;
}

Parsed parse_json(const std::string& text, const std::string& what) {
  if (text.empty()) return {json(), Problem::bad_request("the " + what + " is empty; expected a JSON object")};
  if (too_deep(text)) {
    return {json(), Problem::bad_request("the " + what + " nests deeper than " + std::to_string(kMaxJsonDepth) + " levels")};
  }
  try {
    return {json::parse(text), std::nullopt};
  } catch (const json::exception& e) {
    // parse_error, or out_of_range 406: a number too large for a double.
    std::string m = e.what();
    const auto colon = m.find("parse error");
    if (colon != std::string::npos) {
      m = m.substr(colon);
    } else if (const auto tag = m.find("] "); tag != std::string::npos) {
      m = m.substr(tag + 2);
    }
    return {json(), Problem{400, "malformed-json", "the " + what + " is not valid JSON: " + m, ""}};
  }
}

std::optional<Problem> only_members(const json& obj, std::initializer_list<const char*> allowed, const std::string& path) {
  for (const auto& item : obj.items()) {
    // Not a structured binding: clang 14 (the sanitizer builds) cannot capture one in a lambda.
    const std::string& k = item.key();
    if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return k == a; })) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      return Problem::invalid("unknown member; expected: " + list, path.empty() ? k : path + "." + k);
    }
  }
  return std::nullopt;
}

std::optional<Problem> expect_object(const json& j, const std::string& path) {
  if (!j.is_object()) return Problem::invalid(std::string("expected a JSON object, got ") + j.type_name(), path);
  return std::nullopt;
}

// Reads an optional string member; a problem when present but not a string.
std::optional<Problem> opt_string(const json& obj, const char* key, std::optional<std::string>* out,
                                  std::size_t max) {
  if (!obj.contains(key) || obj[key].is_null()) return std::nullopt;
  if (!obj[key].is_string()) return Problem::invalid(std::string("expected a string, got ") + obj[key].type_name(), key);
  if (obj[key].get_ref<const std::string&>().size() > max) {
    return Problem::invalid("longer than " + std::to_string(max) + " bytes", key);
  }
  *out = obj[key].get<std::string>();
  return std::nullopt;
}

// A binding object {"role": "object", …} → RoleBinding (sorted by role).
std::optional<Problem> parse_binding(const json& obj, const std::string& path, RoleBinding* out) {
  if (!obj.is_object()) {
    return Problem::invalid(std::string("expected an object mapping roles to object names, got ") + obj.type_name(), path);
  }
  for (const auto& [role, object] : obj.items()) {
    if (!valid_name(role)) return Problem::invalid("role names are 1-64 letters, digits, '-', '_' or '.'", path + "." + role);
    if (!object.is_string() || object.get_ref<const std::string&>().empty() ||
        object.get_ref<const std::string&>().size() > 256) {
      return Problem::invalid("expected the name of an object (a non-empty string of at most 256 bytes)", path + "." + role);
    }
    out->emplace_back(role, object.get<std::string>());
  }
  if (auto s = validate_binding(*out); !s) return Problem::invalid(s.error().message, path);
  return std::nullopt;
}

std::string roles_list(const std::vector<std::string>& roles) {
  std::string out;
  for (const auto& r : roles) out += (out.empty() ? "" : ", ") + r;
  return out;
}

std::optional<Problem> idempotency_of(const Call& c, std::optional<storage::IdempotencyKey>* out) {
  if (!c.req.has_header("Idempotency-Key")) return std::nullopt;
  const auto key = c.req.get_header_value("Idempotency-Key");
  if (!valid_token(key, 200)) {
    return Problem::invalid("Idempotency-Key must be 1-200 letters, digits, '-', '_', '.' or ':'", "Idempotency-Key");
  }
  *out = storage::IdempotencyKey{key, c.req.method + " " + c.req.path + " " + sha256_hex(c.body)};
  return std::nullopt;
}


std::optional<std::int64_t> parse_id(const std::string& s) {
  if (s.empty() || s.size() > 18 || !std::all_of(s.begin(), s.end(), ::isdigit)) return std::nullopt;
  return std::stoll(s);
}

std::optional<Problem> parse_page(const httplib::Request& req, storage::Page* page) {
  if (req.has_param("page_size")) {
    auto n = parse_id(req.get_param_value("page_size"));
    if (!n || *n < 1 || *n > kMaxPageSize) {
      return Problem::invalid("page_size must be an integer in [1, " + std::to_string(kMaxPageSize) + "]", "page_size");
    }
    page->size = static_cast<std::int32_t>(*n);
  }
  if (req.has_param("page_token")) {
    const auto v = req.get_param_value("page_token");
    std::optional<std::int64_t> after;
    if (v.size() > 1 && v[0] == 'p') after = parse_id(v.substr(1));
    if (!after) return Problem::invalid("not a page token returned by this route", "page_token");
    page->after_id = *after;
  }
  return std::nullopt;
}

nlohmann::json page_token(const std::optional<std::int64_t>& next_after_id) {
  return next_after_id ? json("p" + std::to_string(*next_after_id)) : json(nullptr);
}


// The optional `verbs` (array of names) and `binding` members of a request.
std::optional<Problem> verbs_and_binding(const json& j, std::vector<std::string>* verbs, RoleBinding* binding,
                                         std::size_t max_verbs) {
  if (j.contains("verbs") && !j["verbs"].is_null()) {
    if (!j["verbs"].is_array()) {
      return Problem::invalid(std::string("expected an array of verb names, got ") + j["verbs"].type_name(), "verbs");
    }
    if (j["verbs"].size() > max_verbs) return Problem::invalid("at most " + std::to_string(max_verbs) + " verbs", "verbs");
    for (std::size_t i = 0; i < j["verbs"].size(); ++i) {
      if (!j["verbs"][i].is_string()) return Problem::invalid("expected a verb name", "verbs[" + std::to_string(i) + "]");
      verbs->push_back(j["verbs"][i].get<std::string>());
    }
  }
  if (j.contains("binding") && !j["binding"].is_null()) {
    if (auto e = parse_binding(j["binding"], "binding", binding)) return e;
  }
  return std::nullopt;
}

std::optional<Problem> json_body(const Call& c, json* out) {
  if (!is_json_type(media_type(c.req))) {
    return Problem{415, "unsupported-media-type", "send the body as application/json", "Content-Type"};
  }
  auto p = parse_json(c.body);
  if (p.problem) return p.problem;
  if (auto e = expect_object(p.value, "")) return e;
  *out = std::move(p.value);
  return std::nullopt;
}


}  // namespace verbd::api::input
