// /metrics stays bounded and well-formed whatever method a client sends
// (issue #17, finding 5: 20 000 made-up methods grew it to 41 MB, written
// unescaped).
#include "api/metrics.h"

#include <gtest/gtest.h>

#include <string>

namespace verbd::api {
namespace {

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(Metrics, UnknownMethodsShareOneSeriesAndLabelsAreEscaped) {
  Metrics m;
  for (int i = 0; i < 20000; ++i) m.observe("unmatched", "X" + std::to_string(i), 400, 0.001);
  m.observe("unmatched", "GE\"T}", 400, 0.001);
  m.observe("/v1/verbs", "GET", 200, 0.001);
  m.observe("a\"b\\c\nd", "POST", 201, 0.001);
  std::string out;
  m.render(out);
  EXPECT_EQ(count(out, "verbd_http_requests_total{"), 3u) << out.substr(0, 2000);
  EXPECT_NE(out.find("verbd_http_requests_total{route=\"unmatched\",method=\"other\",status=\"400\"} 20001"),
            std::string::npos);
  EXPECT_NE(out.find("method=\"GET\",status=\"200\"} 1"), std::string::npos);
  EXPECT_NE(out.find("route=\"a\\\"b\\\\c\\nd\""), std::string::npos);
  EXPECT_EQ(out.find("GE\"T}"), std::string::npos);
  EXPECT_LT(out.size(), 10000u);
  EXPECT_EQ(m.total(), 20003u);
}

}  // namespace
}  // namespace verbd::api
