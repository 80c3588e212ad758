// The web UI's files (clients/web/), embedded in the binary at build time
// by cmake/embed_ui.cmake, so that the daemon and its container serve the UI
// with nothing installed beside them. Served at /ui/ by api/ui_routes.cpp.
#pragma once

#include <span>
#include <string_view>

namespace verbd::api {

struct UiAsset {
  std::string_view path;          // relative to clients/web/: "index.html", "views/player.js"
  std::string_view content_type;  // from the extension
  std::string_view bytes;
};

// Every embedded file, sorted by path.
std::span<const UiAsset> ui_assets();

// The file at `path` (relative, no leading slash), or nullptr.
const UiAsset* find_ui_asset(std::string_view path);

}  // namespace verbd::api
