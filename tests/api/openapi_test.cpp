// The OpenAPI document is true: every route the Api registers is documented
// (path and method) and every documented operation is a registered route.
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

// The transport and the overload answers reach every route: each operation
// documents them, and each that takes a body documents 413.
TEST(OpenApi, EveryOperationListsTheRefusalsAnyRequestMayGet) {
  const auto doc = openapi_document();
  for (const auto& [p, item] : doc["paths"].items()) {
    for (const auto& [method, op] : item.items()) {
      if (method == "parameters") continue;
      for (const char* status : {"400", "408", "414", "431", "503"}) {
        EXPECT_TRUE(op["responses"].contains(status)) << method << " " << p << " lacks " << status;
      }
      if (method == "post" || method == "put") {
        EXPECT_TRUE(op["responses"].contains("413")) << method << " " << p << " lacks 413";
      }
    }
  }
  EXPECT_EQ(doc["paths"]["/livez"]["get"]["responses"]["503"]["$ref"], "#/components/responses/Unavailable");
  EXPECT_EQ(doc["paths"]["/livez"]["get"]["responses"]["400"]["$ref"], "#/components/responses/BadFraming");
}

}  // namespace
}  // namespace verbd::api
