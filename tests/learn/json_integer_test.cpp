// Integer fields of the model codecs (core/learn/json_integer.h): a
// floating-point or out-of-range value is an Error naming the model, not a
// silently truncated number (2.5 nodes read as 2) or the undefined
// float-to-integer conversion the vfsm_json fuzz harness found (1e50 nodes).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/learn/json_integer.h"
#include "core/learn/ml_model.h"
#include "core/learn/signature.h"
#include "core/learn/vfsm.h"

namespace verbd {
namespace {

using nlohmann::json;

json machine() {
  return json::parse(R"j({"format": "verbd.vfsm/1", "nodes": 2, "terminal": [1],
                         "edges": [{"from": 0, "to": 1, "label": ["Collision(agent,place)"]}]})j");
}

TEST(JsonInteger, AVfsmWithAFractionalOrHugeNodeCountIsRefused) {
  SymbolTable symbols;
  ASSERT_TRUE(Vfsm::from_json(machine(), symbols).ok());
  for (const json& bad : {json(2.5), json(2.2e50), json(-1), json("2")}) {
    json j = machine();
    j["nodes"] = bad;
    auto v = Vfsm::from_json(j, symbols);
    EXPECT_FALSE(v.ok()) << "nodes: " << bad.dump();
  }
  json j = machine();
  j["edges"][0]["to"] = 1.0;
  EXPECT_FALSE(Vfsm::from_json(j, symbols).ok());
  j = machine();
  j["terminal"] = 1;
  EXPECT_FALSE(Vfsm::from_json(j, symbols).ok());
}

TEST(JsonInteger, SignatureAndMlCountsMustBeIntegers) {
  SymbolTable symbols;
  Signature empty;
  json sig = empty.to_json(symbols);
  ASSERT_TRUE(Signature::from_json(sig, symbols).ok());
  sig["count"] = 1.5;
  EXPECT_FALSE(Signature::from_json(sig, symbols).ok());
  sig = empty.to_json(symbols);
  sig["rows"] = 5;
  EXPECT_FALSE(Signature::from_json(sig, symbols).ok());

  json ml = {{"format", "verbd.ml/1"}, {"traces", 3}, {"variance_floor", 1e-4}, {"probability_floor", 1e-9},
             {"features", json::array()}};
  ASSERT_TRUE(MlModel::from_json(ml, symbols).ok());
  ml["traces"] = 3.7;
  EXPECT_FALSE(MlModel::from_json(ml, symbols).ok());
  ml["traces"] = 1e300;
  EXPECT_FALSE(MlModel::from_json(ml, symbols).ok());
}

TEST(JsonInteger, ChecksTheTargetRange) {
  EXPECT_EQ(json_integer<std::int32_t>(json(-5)), -5);
  EXPECT_EQ(json_integer<std::uint32_t>(json(4294967295u)), 4294967295u);
  EXPECT_THROW(json_integer<std::uint32_t>(json(4294967296ull)), json::out_of_range);
  EXPECT_THROW(json_integer<std::uint32_t>(json(-1)), json::out_of_range);
  EXPECT_THROW(json_integer<std::int32_t>(json(2147483648ll)), json::out_of_range);
  EXPECT_THROW(json_integer<std::int32_t>(json(1.0)), json::type_error);
}

}  // namespace
}  // namespace verbd
