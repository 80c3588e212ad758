// Fuzz harness: the whole HTTP request path — verbd's transport
// (server::GuardedServer: deadlines, header caps, body framing) and
// cpp-httplib's request parser, then verbd's middleware (request id, authentication, size checks), router
// and handlers on a real store (tests/fuzz/http_fixture.h). The input is the
// raw bytes a client sends on one connection, possibly several pipelined
// requests.
#include "tests/fuzz/http_fixture.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  verbd::fuzz::http_fixture().run(data, size);
  return 0;
}
