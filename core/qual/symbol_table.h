// SymbolTable: interns proposition strings ("Collision(agent,place)") to dense
// integer ids 0, 1, 2, … in order of first appearance. Everything past parsing
// works on ids; names come back for output and for name-ordered ties.
//
// Ids are only meaningful with the table that issued them. Not thread-safe for
// interning; concurrent const use (name(), find(), rank()) is safe once no
// thread interns any more.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace verbd {

using PropId = std::uint32_t;

class SymbolTable {
 public:
  // Largest number of distinct symbols: ids must fit in 30 bits so that an
  // Allen token (two ids and a relation) packs into one 64-bit key.
  static constexpr std::size_t kMaxSymbols = std::size_t{1} << 30;

  // Returns the id of `name`, adding it when new.
  PropId intern(std::string_view name);
  // The id of `name`, or nullopt when it was never interned.
  std::optional<PropId> find(std::string_view name) const;
  const std::string& name(PropId id) const { return names_[id]; }
  std::size_t size() const { return names_.size(); }

  // Compares two ids by their names (byte order), for deterministic ordering
  // that does not depend on the order in which names were interned.
  bool name_less(PropId a, PropId b) const { return names_[a] < names_[b]; }

 private:
  struct Hash {
    using is_transparent = void;
    std::size_t operator()(std::string_view s) const { return std::hash<std::string_view>{}(s); }
  };
  std::unordered_map<std::string, PropId, Hash, std::equal_to<>> ids_;
  std::vector<std::string> names_;
};

}  // namespace verbd
