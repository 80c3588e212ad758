#include "core/qual/utf8.h"

#include <gtest/gtest.h>

#include <string>

namespace verbd {
namespace {

TEST(Utf8, WellFormedTextHasNoInvalidByte) {
  EXPECT_EQ(first_invalid_utf8(""), std::nullopt);
  EXPECT_EQ(first_invalid_utf8("Collision(agent,place)"), std::nullopt);
  EXPECT_EQ(first_invalid_utf8("\xC3\x9C" "ber"), std::nullopt);             // Ü
  EXPECT_EQ(first_invalid_utf8("\xE2\x82\xAC"), std::nullopt);                // €
  EXPECT_EQ(first_invalid_utf8("\xF0\x9D\x84\x9E"), std::nullopt);            // 𝄞
  EXPECT_EQ(first_invalid_utf8("\xF4\x8F\xBF\xBF"), std::nullopt);            // U+10FFFF
  EXPECT_EQ(first_invalid_utf8(std::string("a\0b", 3)), std::nullopt);        // NUL is valid UTF-8
}

TEST(Utf8, NamesTheFirstByteThatStartsNoWellFormedSequence) {
  EXPECT_EQ(first_invalid_utf8("A\xff(x)"), 1u);             // never valid
  EXPECT_EQ(first_invalid_utf8("ab\x80"), 2u);               // a lone continuation byte
  EXPECT_EQ(first_invalid_utf8("\xC0\x80"), 0u);             // overlong NUL
  EXPECT_EQ(first_invalid_utf8("\xE0\x80\xAF"), 0u);         // overlong 3-byte
  EXPECT_EQ(first_invalid_utf8("\xF0\x80\x80\xAF"), 0u);     // overlong 4-byte
  EXPECT_EQ(first_invalid_utf8("x\xED\xA0\x80"), 1u);        // a UTF-16 surrogate
  EXPECT_EQ(first_invalid_utf8("\xF4\x90\x80\x80"), 0u);     // above U+10FFFF
  EXPECT_EQ(first_invalid_utf8("ok\xE2\x82"), 2u);           // truncated at the end
  EXPECT_EQ(first_invalid_utf8("\xC3(x"), 0u);               // a lead byte without its continuation
  EXPECT_EQ(first_invalid_utf8("\xC3\x9C\xFE"), 2u);         // after a valid character
}

}  // namespace
}  // namespace verbd
