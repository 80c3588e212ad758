// Fuzz harness: MlModel::from_json (core/learn/ml_model.h): the ML baseline's
// model as `verbd execute` reads it.
// The shared body is in model_json_fuzz.h.
#include "core/learn/ml_model.h"
#include "tests/fuzz/model_json_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return verbd::fuzz::read_model<verbd::MlModel>(data, size);
}
