#include "api/ui_routes.h"

#include <string>

#include <httplib.h>

#include "api/etag.h"
#include "api/problem.h"
#include "api/ui_assets.h"

namespace verbd::api {

bool is_ui_path(std::string_view path) { return path == "/" || path == "/ui" || path.starts_with("/ui/"); }

void serve_ui(const httplib::Request& req, httplib::Response& res) {
  const std::string_view path = req.path;
  if (path == "/" || path == "/ui") {
    res.status = 308;
    res.set_header("Location", "/ui/");
    return;
  }
  std::string_view file = path.substr(4);  // after "/ui/"
  if (file.empty()) file = "index.html";
  // A lookup in the embedded table: no path reaches the file system.
  const UiAsset* asset = find_ui_asset(file);
  if (asset == nullptr) {
    send_problem(res, Problem::not_found("the web UI has no file " + std::string(path)), req.path,
                 res.get_header_value("X-Request-ID"));
    return;
  }
  const std::string etag = strong_etag(asset->bytes);
  res.set_header("Content-Security-Policy", std::string(kUiContentSecurityPolicy));
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("Referrer-Policy", "no-referrer");
  res.set_header("X-Frame-Options", "DENY");
  res.set_header("Cross-Origin-Opener-Policy", "same-origin");
  res.set_header("Cache-Control", "no-cache");
  res.set_header("ETag", etag);
  if (matches_etag(req, etag)) {
    res.status = 304;
    return;
  }
  res.status = 200;
  res.set_content(std::string(asset->bytes), std::string(asset->content_type));
}

}  // namespace verbd::api
