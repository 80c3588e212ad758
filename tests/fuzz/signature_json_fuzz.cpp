// Fuzz harness: Signature::from_json_text (core/learn/signature.h), the reader
// of the stored signatures (the trainer's and the classifier's), on the raw
// bytes; a signature it reads is written back, and that text must read again
// into the same signature. Then the document form through the shared body of
// model_json_fuzz.h.
#include <cstdlib>
#include <string_view>

#include "core/learn/signature.h"
#include "tests/fuzz/model_json_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  verbd::SymbolTable symbols;
  const auto read = verbd::Signature::from_json_text(std::string_view(reinterpret_cast<const char*>(data), size), symbols);
  if (read) {
    const std::string text = read->to_json_text(symbols);
    verbd::SymbolTable again;
    const auto back = verbd::Signature::from_json_text(text, again);
    if (!back || back->to_json_text(again) != text) std::abort();
  }
  return verbd::fuzz::read_model<verbd::Signature>(data, size);
}
