// Action: one control input of a WW2D agent for one action period (10 Box2D
// steps of 15 ms). Four bits F, L, R, B as the teacher files write them
// ("1000" = forward, "0100" = left, "0010" = right, "0001" = back); F+B and
// L+R are excluded, which leaves 9 actions. Plain value; thread-safe.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "core/qual/result.h"

namespace verbd::sim {

struct Action {
  // Bit values, in the order the teacher files write them.
  static constexpr std::uint8_t kForward = 8, kLeft = 4, kRight = 2, kBack = 1;
  std::uint8_t bits = 0;

  bool forward() const { return bits & kForward; }
  bool left() const { return bits & kLeft; }
  bool right() const { return bits & kRight; }
  bool back() const { return bits & kBack; }
  // True unless F+B or L+R are both set, or a bit above B-F is set.
  bool valid() const;
  // "1000" etc.
  std::string str() const;

  friend bool operator==(Action, Action) = default;
};

// The nine valid actions, "0000" first, in increasing bit order.
const std::array<Action, 9>& all_actions();

// Parses four characters of '0'/'1'. Errors say what was found and that
// F+B / L+R are excluded.
Result<Action> parse_action(std::string_view bits);

}  // namespace verbd::sim
