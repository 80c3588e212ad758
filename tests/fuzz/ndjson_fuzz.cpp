// Fuzz harness: NDJSON demonstration uploads (the header line, then one
// state, fluent or frame per line; api/demonstrations_routes.cpp), sent as
// the body of POST /v1/verbs/{verb}/demonstrations through the real server
// (tests/fuzz/http_fixture.h). The verb does not exist, so a body that
// decodes ends in a 404 instead of a stored demonstration: the database
// stays empty and every input costs the same.
#include <string>

#include "tests/fuzz/http_fixture.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string request = "POST /v1/verbs/fuzz-none/demonstrations HTTP/1.1\r\nHost: fuzz\r\n"
                        "Content-Type: application/x-ndjson\r\nConnection: close\r\n"
                        "Authorization: Bearer ";
  request += verbd::fuzz::kWriteSecret;
  request += "\r\nContent-Length: " + std::to_string(size) + "\r\n\r\n";
  request.append(reinterpret_cast<const char*>(data), size);
  verbd::fuzz::http_fixture().run(reinterpret_cast<const std::uint8_t*>(request.data()), request.size());
  return 0;
}
