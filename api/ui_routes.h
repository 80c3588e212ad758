// The web UI's routes: GET / and /ui redirect to /ui/, GET /ui/<file> answers
// an embedded file (api/ui_assets.h), /ui/ is index.html. They are open (the
// files hold no data; every request the UI makes carries the tab's key), are
// not API operations (not in the OpenAPI document), and answer every file
// with a strict Content-Security-Policy: scripts, styles and connections to
// the daemon's own origin only.
#pragma once

#include <string_view>

namespace httplib {
struct Request;
struct Response;
}  // namespace httplib

namespace verbd::api {

// The policy every UI file is served with.
inline constexpr std::string_view kUiContentSecurityPolicy =
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; "
    "connect-src 'self'; font-src 'self'; manifest-src 'self'; base-uri 'none'; form-action 'self'; "
    "frame-ancestors 'none'";

// Whether `path` is one of the UI's ("/", "/ui", "/ui/…").
bool is_ui_path(std::string_view path);

// Answers a GET or HEAD of a UI path: the file with its media type, a strong
// ETag (If-None-Match → 304) and Cache-Control: no-cache, so a new binary's
// files are fetched at once; 404 problem+json for a file that is not there.
void serve_ui(const httplib::Request& req, httplib::Response& res);

}  // namespace verbd::api
