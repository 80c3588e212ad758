// UTF-8 validation of text from outside (HTTP bodies and parameters, Lisp
// and YAML files). Everything verbd stores or answers is JSON, whose strict
// writer throws on invalid UTF-8: text is checked where it enters, so that a
// bad byte is a clear 400 naming where it is, never an exception deep inside.
// Pure functions; thread-safe.
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>

namespace verbd {

// The byte offset of the first byte that does not start a well-formed UTF-8
// sequence (RFC 3629: no overlong forms, no surrogates, nothing above
// U+10FFFF, no truncated sequence); nullopt when all of `text` is valid.
std::optional<std::size_t> first_invalid_utf8(std::string_view text);

}  // namespace verbd
