// input::parse_json (api/input.h): any text is a value or a 400 problem,
// never an exception — found by the fuzz harnesses (tests/fuzz/).
#include <gtest/gtest.h>

#include "api/input.h"

namespace verbd::api {
namespace {

TEST(ParseJson, ANumberTooLargeForADoubleIsMalformedJsonNotAnException) {
  for (const char* text : {"[1e400]", "{\"end\": 11e308}", "-1e3080", "[0.5, 1e309]"}) {
    input::Parsed p;
    EXPECT_NO_THROW(p = input::parse_json(text)) << text;
    ASSERT_TRUE(p.problem.has_value()) << text;
    EXPECT_EQ(p.problem->status, 400) << text;
    EXPECT_EQ(p.problem->type, "malformed-json") << text;
    EXPECT_NE(p.problem->detail.find("request body"), std::string::npos) << p.problem->detail;
  }
}

TEST(ParseJson, LargeButFiniteNumbersStillParse) {
  const auto p = input::parse_json("[1e308, -1.7e308, 18446744073709551616]");
  ASSERT_FALSE(p.problem.has_value()) << p.problem->detail;
  EXPECT_EQ(p.value.size(), 3u);
}

}  // namespace
}  // namespace verbd::api
