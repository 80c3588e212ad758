// INTERNAL to storage/: what both Store implementations (SqliteStore,
// PgStore) share beside their database plumbing — error values for damaged
// rows, the decoding of a stored relational form, the training-set rule and
// the paging of list queries. Include only from storage/*.cpp.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "storage/relational_codec.h"
#include "storage/store.h"

namespace verbd::storage {

// A kInternal error: `what` failed because of `detail` (a damaged row, an
// unexpected SQLite error); for the log, not the client.
inline Error internal(const std::string& what, const std::string& detail) {
  return {ErrorCode::kInternal, what + ": " + detail, ""};
}

// Stored demonstration `id`'s relational form, decoded from its column;
// a blob that does not decode is a damaged row (kInternal naming it).
inline Result<RelationalTrace> stored_relational(std::int64_t id, std::string_view blob) {
  auto rel = relational_from_blob(blob);
  if (!rel) return internal("stored demonstration " + std::to_string(id), rel.error().describe());
  return rel;
}

// Whether a demonstration with this label is in one of its verb's training
// sets (success: the signature and vfsm-positive; violation: vfsm-negative).
inline bool in_training_set(const std::optional<Label>& label) {
  return label == Label::kSuccess || label == Label::kViolation;
}

// A page from rows read with LIMIT page.size + 1: the extra row, when there
// is one, only says that more follow.
// `key` gives the cursor of a row (its id, unless the list pages by another column).
template <typename T, typename Key>
Paged<T> page_of(std::vector<T> rows, const Page& page, Key key) {
  Paged<T> out{std::move(rows), std::nullopt};
  if (out.items.size() > static_cast<std::size_t>(page.size)) {
    out.items.pop_back();
    out.next_after_id = key(out.items.back());
  }
  return out;
}
template <typename T>
Paged<T> page_of(std::vector<T> rows, const Page& page) {
  return page_of(std::move(rows), page, [](const T& row) { return row.id; });
}

}  // namespace verbd::storage
