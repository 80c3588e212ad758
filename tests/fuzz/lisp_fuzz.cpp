// Fuzz harness: the Kerr Lisp fluent-file reader (core/qual/lisp_reader),
// which reads POST /v1/verbs/{verb}:import bodies. Any input must give
// episodes or an error, never a crash, a hang or unbounded memory.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/qual/lisp_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  verbd::SymbolTable symbols;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto episodes = verbd::parse_kerr_text(text, "fuzz.lisp", "fuzz", symbols);
  if (episodes) {
    std::size_t fluents = 0;
    for (const auto& e : *episodes) fluents += e.fluents.size();
    (void)fluents;
  } else {
    (void)episodes.error().describe();
  }
  return 0;
}
