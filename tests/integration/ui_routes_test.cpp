// Issue #19: the web UI served by the real daemon, without a browser: / and
// /ui redirect to /ui/, every embedded file answers with its media type and
// the strict CSP, a strong ETag revalidates to 304, a file that is not
// embedded (or a path that tries to climb out) is a 404 problem, and with
// keys the files are open while the API stays closed, and only GET/HEAD of
// the files are.
#include <gtest/gtest.h>

#include "api/ui_assets.h"
#include "api/ui_routes.h"
#include "daemon.h"
#include "http_util.h"

namespace verbd::testing {
namespace {

class UiRoutes : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = temp_dir("ui");
    daemon_ = std::make_unique<Daemon>(dir_ + "/verbd.db", std::vector<std::string>{
        "--api-keys", write_key_file(dir_, "write ui s3cret-ui-routes-key\n")});
    ASSERT_TRUE(daemon_->start());
  }
  void TearDown() override {
    daemon_.reset();
    std::filesystem::remove_all(dir_);
  }
  std::string dir_;
  std::unique_ptr<Daemon> daemon_;
};

TEST_F(UiRoutes, TheRootAndUiRedirectToTheIndex) {
  auto c = daemon_->client();
  for (const char* path : {"/", "/ui"}) {
    auto r = c->Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 308) << path;
    EXPECT_EQ(r->get_header_value("Location"), "/ui/") << path;
  }
}

TEST_F(UiRoutes, EveryEmbeddedFileIsServedWithItsTypeAndTheStrictPolicy) {
  auto c = daemon_->client();
  ASSERT_FALSE(api::ui_assets().empty());
  ASSERT_NE(api::find_ui_asset("index.html"), nullptr);
  for (const auto& a : api::ui_assets()) {
    const std::string path = "/ui/" + std::string(a.path);
    auto r = c->Get(path);  // no key: the files are open
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 200) << path;
    EXPECT_EQ(r->body, a.bytes) << path;
    EXPECT_EQ(r->get_header_value("Content-Type"), a.content_type) << path;
    EXPECT_EQ(r->get_header_value("Content-Security-Policy"), api::kUiContentSecurityPolicy) << path;
    EXPECT_EQ(r->get_header_value("X-Content-Type-Options"), "nosniff") << path;
  }
  auto index = c->Get("/ui/");
  ASSERT_TRUE(index);
  EXPECT_EQ(index->body, api::find_ui_asset("index.html")->bytes);
}

TEST_F(UiRoutes, AnETagRevalidatesWithoutABody) {
  auto c = daemon_->client();
  auto first = c->Get("/ui/app.js");
  ASSERT_TRUE(first);
  const auto etag = first->get_header_value("ETag");
  ASSERT_FALSE(etag.empty());
  auto again = c->Get("/ui/app.js", {{"If-None-Match", etag}});
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 304);
  EXPECT_TRUE(again->body.empty());
  auto other = c->Get("/ui/app.js", {{"If-None-Match", "\"another\""}});
  ASSERT_TRUE(other);
  EXPECT_EQ(other->status, 200);
}

TEST_F(UiRoutes, WhatIsNotEmbeddedIsANotFoundProblem) {
  auto c = daemon_->client();
  for (const char* path : {"/ui/nope.js", "/ui/%2e%2e/v1/verbs", "/ui/..%2fv1%2fverbs", "/ui//etc/passwd",
                           "/ui/views/", "/ui/README.md"}) {
    auto r = c->Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 404) << path;
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json") << path;
  }
}

TEST_F(UiRoutes, WithKeysTheApiStaysClosedAndOnlyReadingTheFilesIsOpen) {
  auto c = daemon_->client();
  EXPECT_EQ(get(*c, "/v1/verbs").status, 401);
  EXPECT_EQ(get(*c, "/v1/verbs", {{"Authorization", "Bearer s3cret-ui-routes-key"}}).status, 200);
  // A write to a UI path is not let through unauthenticated.
  auto r = c->Post("/ui/index.html", "x", "text/plain");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 401);
}

}  // namespace
}  // namespace verbd::testing
