// Fuzz harness: the "fluents" trace format of the API (api/trace_codec.cpp),
// through the shared body in trace_fuzz.h.
#include "tests/fuzz/trace_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return verbd::fuzz::decode_trace("fluents", data, size);
}
