// Fuzz harness: Signature::from_json (core/learn/signature.h): the signature
// models the classifier reads back (api/classifier.cpp, storage/models.cpp).
// The shared body is in model_json_fuzz.h.
#include "core/learn/signature.h"
#include "tests/fuzz/model_json_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return verbd::fuzz::read_model<verbd::Signature>(data, size);
}
