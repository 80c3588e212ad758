// The body of the model-JSON fuzz harnesses (signature_json_fuzz.cpp,
// vfsm_json_fuzz.cpp, ml_model_json_fuzz.cpp): the input is parsed by
// nlohmann::json, as the API and the store do, and read by Model::from_json;
// an object holding a "machine" member (the shape of PUT …/model) is read as
// that member too. A model that parses is written back and read again.
//
// Harness-local; single-threaded as libFuzzer calls it.
#pragma once

#include <cstddef>
#include <cstdint>

#include <nlohmann/json.hpp>

#include "core/qual/symbol_table.h"

namespace verbd::fuzz {

template <typename Model>
void read_model_value(const nlohmann::json& j) {
  SymbolTable symbols;
  auto m = Model::from_json(j, symbols);
  if (!m) return;
  SymbolTable again;
  (void)Model::from_json(m->to_json(symbols), again);
}

template <typename Model>
int read_model(const std::uint8_t* data, std::size_t size) {
  const auto parsed = nlohmann::json::parse(data, data + size, nullptr, false);
  if (parsed.is_discarded()) return 0;
  read_model_value<Model>(parsed);
  if (parsed.is_object() && parsed.contains("machine")) read_model_value<Model>(parsed["machine"]);
  return 0;
}

}  // namespace verbd::fuzz
