// Random identifiers the server hands out: request ids (X-Request-ID) and
// live-recognition stream ids. They only need to be unique and unguessable
// enough not to collide, not secret, and are deliberately not seeded: they
// take no part in any result, so determinism (DESIGN §6) does not apply.
//
// Thread-safe: each thread draws from its own generator.
#pragma once

#include <string>

namespace verbd::api {

// 32 lower-case hex digits (128 random bits).
std::string random_hex_id();

}  // namespace verbd::api
