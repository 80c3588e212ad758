// The binary form of stored relational traces (storage/relational_codec.h):
// round trips, and every damaged blob refused with an Error (never a crash,
// an out-of-bounds read or a huge allocation: run under ASan too).
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "storage/codecs.h"
#include "storage/relational_codec.h"

namespace verbd::storage {
namespace {

using namespace std::string_literals;

RelationalTrace sample() {
  return RelationalTrace{{{"Collision(r2,home)", 0, 3},
                          {"Motion(r2,)", 1, 2},
                          {"Collision(r2,home)", 5, 9},
                          {"Über(röbot,家)", 2, 4},
                          {"", 0, 0}},
                         12};
}

void expect_round_trip(const RelationalTrace& t) {
  auto back = relational_from_blob(relational_to_blob(t));
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(*back, t);
}

TEST(RelationalBlob, RoundTrips) {
  expect_round_trip(RelationalTrace{});
  expect_round_trip(RelationalTrace{{}, 40});
  expect_round_trip(sample());
  constexpr auto kMin = std::numeric_limits<std::int32_t>::min();
  constexpr auto kMax = std::numeric_limits<std::int32_t>::max();
  // Whatever int32s the struct holds come back, even intervals no decoder makes.
  expect_round_trip(RelationalTrace{{{"a", kMin, kMax}, {"b", kMax, kMin}, {"c", -5, -7}}, kMin});
  expect_round_trip(RelationalTrace{{{std::string(300, 'x'), 0, 1}}, kMax});
}

TEST(RelationalBlob, StoresEachPropositionOnce) {
  RelationalTrace t;
  t.length = 1000;
  for (int i = 0; i < 500; ++i) t.fluents.push_back({"DistanceDecreasing(r2,home)", 2 * i, 2 * i + 1});
  const auto blob = relational_to_blob(t);
  EXPECT_LT(blob.size(), 4 * t.fluents.size() + 40);
  EXPECT_LT(blob.size() * 5, relational_to_json(t).size());
  expect_round_trip(t);
}

TEST(RelationalBlob, EveryStrictPrefixIsRefused) {
  const auto blob = relational_to_blob(sample());
  for (std::size_t n = 0; n < blob.size(); ++n) {
    auto r = relational_from_blob(std::string_view(blob).substr(0, n));
    ASSERT_FALSE(r.ok()) << "prefix of " << n << " bytes";
    EXPECT_EQ(r.error().code, ErrorCode::kInvalid);
    EXPECT_EQ(r.error().where, "relational");
  }
}

TEST(RelationalBlob, RefusesDamagedBlobs) {
  const auto bad = [](const std::string& b) { return !relational_from_blob(b).ok(); };
  const auto blob = relational_to_blob(sample());
  EXPECT_TRUE(bad(blob + '\0')) << "trailing bytes";
  EXPECT_TRUE(bad(relational_to_json(sample()))) << "the JSON text form";
  EXPECT_TRUE(bad(std::string(1, '\x02') + blob.substr(1))) << "an unknown version";
  const std::string v1(1, static_cast<char>(kRelationalBlobV1));
  // length 0, then counts far beyond the bytes left.
  EXPECT_TRUE(bad(v1 + '\0' + "\xff\xff\xff\xff\x0f"));
  EXPECT_TRUE(bad(v1 + '\0' + '\0' + "\xff\xff\xff\xff\xff\xff\xff\xff\xff\x01"));
  // An over-long varint (eleven bytes) and one past 64 bits.
  EXPECT_TRUE(bad(v1 + "\x80\x80\x80\x80\x80\x80\x80\x80\x80\x80\x00"s + '\0' + '\0'));
  EXPECT_TRUE(bad(v1 + "\x80\x80\x80\x80\x80\x80\x80\x80\x80\x02" + '\0' + '\0'));
  // A length outside int32 (zigzag 2^32).
  EXPECT_TRUE(bad(v1 + "\x80\x80\x80\x80\x10" + '\0' + '\0'));
  // One proposition "a", one fluent: index 1 (out of range), then an end past int32.
  EXPECT_TRUE(bad(v1 + '\0' + "\x01\x01" + "a" + "\x01" + "\x01\x00\x00"s));
  EXPECT_TRUE(bad(v1 + '\0' + "\x01\x01" + "a" + "\x01" + "\x00\xfc\xff\xff\xff\x0f"s + "\x04"));
  EXPECT_TRUE(bad(v1 + '\0' + "\x01\x01" + "a" + "\x01" + "\x00\x00\xff\xff\xff\xff\xff\xff\xff\xff\xff\x01"s));
  // A proposition longer than the blob.
  EXPECT_TRUE(bad(v1 + '\0' + "\x01\x7f" + "a" + '\0'));
  // The smallest valid blobs decode.
  EXPECT_TRUE(relational_from_blob(v1 + '\0' + '\0' + '\0').ok());
  auto one = relational_from_blob(v1 + "\x14" + "\x01\x01" + "a" + "\x01" + "\x00\x04\x06"s);
  ASSERT_TRUE(one.ok()) << one.error().message;
  EXPECT_EQ(*one, (RelationalTrace{{{"a", 2, 5}}, 10}));
}

TEST(RelationalBlob, RandomDamageNeverCrashes) {
  const auto blob = relational_to_blob(sample());
  std::mt19937 rng(7);
  int refused = 0;
  for (int i = 0; i < 20000; ++i) {
    std::string b = blob;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < flips; ++k) b[rng() % b.size()] = static_cast<char>(rng());
    if (rng() % 3 == 0) b.resize(rng() % (b.size() + 1));
    auto r = relational_from_blob(b);
    if (!r.ok()) ++refused;
    else EXPECT_EQ(relational_from_blob(relational_to_blob(*r)).value(), *r);
  }
  EXPECT_GT(refused, 0);
}

}  // namespace
}  // namespace verbd::storage
