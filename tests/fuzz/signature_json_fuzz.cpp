// Fuzz harness: Signature::from_json (core/learn/signature.h): the signature models the classifier reads back (api/classifier.cpp, storage/models.cpp).
// The input is parsed by nlohmann::json, as the API and the store do; an object holding a
// "machine" member is read as that member too (the route's shape). A model
// that parses is written back and read again.
#include <cstddef>
#include <cstdint>

#include <nlohmann/json.hpp>

#include "core/learn/signature.h"

namespace {

void one(const nlohmann::json& j) {
  verbd::SymbolTable symbols;
  auto m = verbd::Signature::from_json(j, symbols);
  if (!m) return;
  verbd::SymbolTable again;
  (void)verbd::Signature::from_json(m->to_json(symbols), again);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parsed = nlohmann::json::parse(data, data + size, nullptr, false);
  if (parsed.is_discarded()) return 0;
  one(parsed);
  if (parsed.is_object() && parsed.contains("machine")) one(parsed["machine"]);
  return 0;
}
