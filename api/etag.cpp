#include "api/etag.h"

#include <httplib.h>

#include "api/auth.h"

namespace verbd::api {

std::string strong_etag(std::string_view body) { return "\"" + sha256_hex(body).substr(0, 32) + "\""; }

bool matches_etag(const httplib::Request& req, const std::string& etag) {
  if (!req.has_header("If-None-Match")) return false;
  const std::string list = req.get_header_value("If-None-Match");
  std::size_t start = 0;
  while (start <= list.size()) {
    auto comma = list.find(',', start);
    if (comma == std::string::npos) comma = list.size();
    std::string tag = list.substr(start, comma - start);
    tag.erase(0, tag.find_first_not_of(" \t"));
    tag.erase(tag.find_last_not_of(" \t") + 1);
    if (tag.starts_with("W/")) tag.erase(0, 2);
    if (tag == "*" || tag == etag) return true;
    start = comma + 1;
  }
  return false;
}

}  // namespace verbd::api
