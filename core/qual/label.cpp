#include "core/qual/label.h"

namespace verbd {

const char* label_name(Label l) {
  switch (l) {
    case Label::kSuccess: return "success";
    case Label::kViolation: return "violation";
    case Label::kNeither: return "neither";
  }
  return "neither";
}

std::optional<Label> parse_label(std::string_view s) {
  for (Label l : {Label::kSuccess, Label::kViolation, Label::kNeither}) {
    if (s == label_name(l)) return l;
  }
  return std::nullopt;
}

}  // namespace verbd
