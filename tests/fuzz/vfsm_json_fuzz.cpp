// Fuzz harness: Vfsm::from_json (core/learn/vfsm.h): a Verb FSM as PUT on a
// verb's model (api/models_routes.cpp), read back by recognition and
// execution.
// The shared body is in model_json_fuzz.h.
#include "core/learn/vfsm.h"
#include "tests/fuzz/model_json_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return verbd::fuzz::read_model<verbd::Vfsm>(data, size);
}
