#include "api/ui_assets.h"

#include <algorithm>

namespace verbd::api {

const UiAsset* find_ui_asset(std::string_view path) {
  const auto all = ui_assets();
  const auto it = std::lower_bound(all.begin(), all.end(), path,
                                   [](const UiAsset& a, std::string_view p) { return a.path < p; });
  return it != all.end() && it->path == path ? &*it : nullptr;
}

}  // namespace verbd::api
