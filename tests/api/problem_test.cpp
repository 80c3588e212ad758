// Problem documents (RFC 9457) and the one mapping of an Error to a problem.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "api/problem.h"

namespace verbd::api {
namespace {

TEST(Problem, DocumentHasTheRfc9457Members) {
  auto j = problem_json(Problem::invalid("end before start", "trace.fluents[0].end"), "/v1/x", "rid");
  EXPECT_EQ(j["status"], 422);
  EXPECT_EQ(j["title"], "Unprocessable Content");
  EXPECT_EQ(j["type"], "urn:verbd:problem:invalid-field");
  EXPECT_EQ(j["field"], "trace.fluents[0].end");
  EXPECT_EQ(j["instance"], "/v1/x");
  EXPECT_EQ(j["request_id"], "rid");
  Error internal{ErrorCode::kInternal, "sqlite: disk I/O error at page 7", ""};
  EXPECT_EQ(problem_from(internal).detail.find("sqlite"), std::string::npos) << "internals leaked";
}

}  // namespace
}  // namespace verbd::api
