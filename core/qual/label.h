// Label: the teacher's verdict on a trace of a verb (DESIGN.md §1) —
// success (a positive example), violation (a negative one) or neither
// (dropped). The one Label of verbd: the validators return it, the store
// keeps it with a demonstration, the API and the experiments print it.
//
// label_name/parse_label are the text form used everywhere (JSON, SQL,
// CSV): "success", "violation", "neither". Pure functions; thread-safe.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace verbd {

enum class Label : std::uint8_t { kSuccess, kViolation, kNeither };

// "success", "violation" or "neither" (a static string).
const char* label_name(Label l);
// The inverse of label_name; nullopt for any other text.
std::optional<Label> parse_label(std::string_view s);

}  // namespace verbd
