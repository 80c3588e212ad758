// Fuzz harness: the API key file (api/auth.h ApiKeys::parse), read at start
// by `verbd serve --api-keys`. Keys that parse are checked against a few
// presented secrets (the constant-time comparison of every stored hash).
#include <cstddef>
#include <cstdint>
#include <string>

#include "api/auth.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto keys = verbd::api::ApiKeys::parse(text, "fuzz.keys");
  if (!keys) {
    (void)keys.error().describe();
    return 0;
  }
  (void)keys->check("");
  (void)keys->check("0123456789abcdef0123456789abcdef");
  (void)keys->check(text);
  return 0;
}
