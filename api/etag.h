// Strong entity tags and If-None-Match, for answers a client may cache and
// revalidate: a model (models_routes.cpp) and the web UI's files (ui_routes.cpp).
#pragma once

#include <string>
#include <string_view>

namespace httplib {
struct Request;
}

namespace verbd::api {

// A strong tag of `body`: a quoted prefix of its SHA-256.
std::string strong_etag(std::string_view body);

// Whether the request's If-None-Match names `etag` (a list, weak tags
// compared weakly, or *).
bool matches_etag(const httplib::Request& req, const std::string& etag);

}  // namespace verbd::api
