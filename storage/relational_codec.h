// The binary form of a RelationalTrace, as the store keeps it in the BLOB
// column demonstrations.relational (schema 7). Every training read decodes
// every stored trace, so the form is made to decode without a parser:
//
//   byte    kRelationalBlobV1 (format version; JSON text never starts so)
//   varint  length                  (zigzag)
//   varint  P, then P propositions: varint byte count, UTF-8 bytes
//             (each distinct proposition once, in order of first use)
//   varint  F, then F fluents: varint prop index (< P), varint start
//             (zigzag), varint end - start (zigzag)
//
// Varints are LEB128 (7 bits a byte, low first). Decoding is hostile-safe:
// a truncated, corrupt or over-long blob, trailing bytes, a count larger than
// the bytes left could hold, or a value outside int32 is a kInvalid Error
// naming "relational"; it never reads out of bounds, and every count is
// bounded by the bytes left before anything is allocated (what it allocates
// is the decoded trace, in which each fluent holds its own copy of its
// proposition, as RelationalTrace does). Proposition bytes are not checked
// for UTF-8 (the store writes only what the API decoded from JSON).
// Pure functions; thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "core/qual/relational_trace.h"
#include "core/qual/result.h"

namespace verbd::storage {

inline constexpr std::uint8_t kRelationalBlobV1 = 0x01;

// The trace in the binary form above (a byte string).
std::string relational_to_blob(const RelationalTrace& trace);
// The trace back; errors as above.
Result<RelationalTrace> relational_from_blob(std::string_view blob);

}  // namespace verbd::storage
