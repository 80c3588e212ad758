// API keys: the key file's format, hashed keys, read and write access.
#include <gtest/gtest.h>

#include "api/auth.h"

namespace verbd::api {
namespace {

TEST(ApiKeys, ParseAndCheck) {
  auto k = ApiKeys::parse("# comment\nwrite ops 0123456789abcdef\nread dash sha256:" +
                              sha256_hex("read-secret-0123456") + "\n",
                          "keys");
  ASSERT_TRUE(k.ok()) << k.error().describe();
  EXPECT_EQ(k->check("0123456789abcdef"), Access::kWrite);
  EXPECT_EQ(k->check("read-secret-0123456"), Access::kRead);
  EXPECT_EQ(k->check("guess"), Access::kNone);
  EXPECT_FALSE(ApiKeys::parse("write ops short\n", "keys").ok());
  EXPECT_FALSE(ApiKeys::parse("admin ops 0123456789abcdef\n", "keys").ok());
  auto e = ApiKeys::parse("write a 0123456789abcdef\nwrite a 0123456789abcdefg\n", "keys");
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().where, "keys:2");
  EXPECT_FALSE(ApiKeys::parse("\n# nothing\n", "keys").ok());
}

}  // namespace
}  // namespace verbd::api
