#include "core/qual/symbol_table.h"

#include <stdexcept>

namespace verbd {

PropId SymbolTable::intern(std::string_view name) {
  if (auto it = ids_.find(name); it != ids_.end()) return it->second;
  if (names_.size() >= kMaxSymbols) throw std::length_error("symbol table full");
  auto id = static_cast<PropId>(names_.size());
  names_.emplace_back(name);
  ids_.emplace(names_.back(), id);
  return id;
}

std::optional<PropId> SymbolTable::find(std::string_view name) const {
  if (auto it = ids_.find(name); it != ids_.end()) return it->second;
  return std::nullopt;
}

}  // namespace verbd
