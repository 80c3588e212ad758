#include "core/sim/action.h"

namespace verbd::sim {

bool Action::valid() const {
  if (bits > 15) return false;
  if (forward() && back()) return false;
  return !(left() && right());
}

std::string Action::str() const {
  std::string s(4, '0');
  if (forward()) s[0] = '1';
  if (left()) s[1] = '1';
  if (right()) s[2] = '1';
  if (back()) s[3] = '1';
  return s;
}

const std::array<Action, 9>& all_actions() {
  static const std::array<Action, 9> actions = [] {
    std::array<Action, 9> a{};
    std::size_t n = 0;
    for (std::uint8_t b = 0; b < 16; ++b) {
      const Action x{b};
      if (x.valid()) a[n++] = x;
    }
    return a;
  }();
  return actions;
}

Result<Action> parse_action(std::string_view bits) {
  if (bits.size() != 4 || bits.find_first_not_of("01") != std::string_view::npos) {
    return Error{"expected four bits F L R B such as '1000', got '" + std::string(bits) + "'", ""};
  }
  Action a;
  if (bits[0] == '1') a.bits |= Action::kForward;
  if (bits[1] == '1') a.bits |= Action::kLeft;
  if (bits[2] == '1') a.bits |= Action::kRight;
  if (bits[3] == '1') a.bits |= Action::kBack;
  if (!a.valid()) {
    return Error{"action '" + std::string(bits) + "' sets forward and back, or left and right, together", ""};
  }
  return a;
}

}  // namespace verbd::sim
