// The OpenAPI document is true: every route the Api registers is documented
// (path and method) and every documented operation is a registered route.
// Also unit tests of the trace codecs, problem documents and API keys.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <set>

#include "api/api.h"
#include "storage/sqlite_store.h"

namespace verbd::api {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), ::tolower);
  return s;
}

TEST(OpenApi, EveryRegisteredRouteIsDocumentedAndViceVersa) {
  const auto path = std::filesystem::temp_directory_path() / ("verbd-openapi-" + std::to_string(::getpid()) + ".db");
  auto store = storage::SqliteStore::open({path.string(), 1000});
  ASSERT_TRUE(store.ok());
  Api api(**store, {});
  const auto& doc = api.openapi();
  ASSERT_TRUE(doc.contains("paths"));
  std::set<std::pair<std::string, std::string>> registered;
  for (const auto& r : api.routes()) {
    registered.emplace(r.path, lower(r.method));
    ASSERT_TRUE(doc["paths"].contains(r.path)) << r.path << " is not documented";
    ASSERT_TRUE(doc["paths"][r.path].contains(lower(r.method))) << r.method << " " << r.path << " is not documented";
    const auto& op = doc["paths"][r.path][lower(r.method)];
    EXPECT_TRUE(op.contains("operationId") && op.contains("summary") && op.contains("responses")) << r.path;
    // Open routes say so in the document, protected ones do not.
    EXPECT_EQ(op.contains("security") && op["security"].empty(), !r.needs_auth) << r.path;
  }
  for (const auto& [p, item] : doc["paths"].items()) {
    for (const auto& [method, op] : item.items()) {
      if (method == "parameters") continue;
      EXPECT_TRUE(registered.count({p, method})) << method << " " << p << " is documented but not registered";
    }
  }
  // Every $ref resolves.
  std::function<void(const nlohmann::json&)> walk = [&](const nlohmann::json& j) {
    if (j.is_object()) {
      if (j.contains("$ref")) {
        const auto ref = j["$ref"].get<std::string>();
        ASSERT_EQ(ref.rfind("#/", 0), 0u);
        EXPECT_NO_THROW(doc.at(nlohmann::json::json_pointer(ref.substr(1)))) << ref;
      }
      for (const auto& [k, v] : j.items()) walk(v);
    } else if (j.is_array()) {
      for (const auto& v : j) walk(v);
    }
  };
  walk(doc);
  store.value().reset();
  std::filesystem::remove(path);
  std::filesystem::remove(path.string() + "-wal");
  std::filesystem::remove(path.string() + "-shm");
}

TEST(TraceCodecs, StatesAreCollapsedIntoFluents) {
  TraceCodecs codecs;
  auto d = codecs.decode({{"states", {{"A"}, {"A"}, {"A", "B"}, nlohmann::json::array()}}}, "trace");
  ASSERT_TRUE(d.ok()) << d.problem.detail;
  EXPECT_EQ(d.value->format, "states");
  EXPECT_EQ(d.value->relational.length, 3);
  ASSERT_EQ(d.value->relational.fluents.size(), 2u);
  EXPECT_EQ(d.value->relational.fluents[0], (storage::NamedFluent{"A", 0, 2}));
  EXPECT_EQ(d.value->relational.fluents[1], (storage::NamedFluent{"B", 1, 2}));
}

TEST(TraceCodecs, FluentsKeepTheirLength) {
  TraceCodecs codecs;
  auto d = codecs.decode({{"fluents", {{{"p", "A(x)"}, {"start", 1}, {"end", 4}}}}, {"length", 9}}, "trace");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d.value->relational.length, 9);
  auto no_len = codecs.decode({{"fluents", {{{"p", "A(x)"}, {"start", 1}, {"end", 4}}}}}, "trace");
  EXPECT_EQ(no_len.value->relational.length, 4);
}

// A format added from outside, as "tracks" was added.
class ConstantFormat final : public TraceFormat {
 public:
  std::string key() const override { return "constant"; }
  Decoded<storage::RelationalTrace> decode(const nlohmann::json&, const std::string&, const TraceLimits&) const override {
    return {storage::RelationalTrace{{{"Const()", 0, 1}}, 1}, {}};
  }
};

TEST(TraceCodecs, AnotherFormatCanBeRegistered) {
  TraceCodecs codecs;
  codecs.add(std::make_unique<ConstantFormat>());
  auto d = codecs.decode({{"constant", true}}, "trace");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d.value->format, "constant");
  auto none = codecs.decode({{"frames", 1}}, "trace");
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.problem.detail.find("states, fluents, tracks, constant"), std::string::npos);
}

TEST(TraceCodecs, ErrorsNameTheField) {
  TraceCodecs codecs;
  auto e = codecs.decode({{"fluents", {{{"p", "A"}, {"start", 3}, {"end", 1}}}}}, "trace");
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.problem.status, 422);
  EXPECT_EQ(e.problem.field, "trace.fluents[0].end");
  auto s = codecs.decode({{"states", {{"ok"}, {std::string(2000, 'x')}}}}, "q");
  EXPECT_EQ(s.problem.field, "q.states[1][0]");
  auto c = codecs.decode({{"states", {{"bad\nline"}}}}, "trace");
  EXPECT_EQ(c.problem.field, "trace.states[0][0]");
}

TEST(Problem, DocumentHasTheRfc9457Members) {
  auto j = problem_json(Problem::invalid("end before start", "trace.fluents[0].end"), "/v1/x", "rid");
  EXPECT_EQ(j["status"], 422);
  EXPECT_EQ(j["title"], "Unprocessable Content");
  EXPECT_EQ(j["type"], "urn:verbd:problem:invalid-field");
  EXPECT_EQ(j["field"], "trace.fluents[0].end");
  EXPECT_EQ(j["instance"], "/v1/x");
  EXPECT_EQ(j["request_id"], "rid");
  storage::StoreError internal{storage::StoreCode::kInternal, "sqlite: disk I/O error at page 7", ""};
  EXPECT_EQ(Problem::from_store(internal).detail.find("sqlite"), std::string::npos) << "internals leaked";
}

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
