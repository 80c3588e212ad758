// The writer thread survives a job that throws (issue #17, finding 1: an
// exception in the writer used to end the process).
#include "storage/writer.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace verbd::storage {
namespace {

TEST(Writer, AJobThatThrowsIsAnErrorAndTheWriterGoesOn) {
  Writer w;
  int ran = 0;
  EXPECT_TRUE(w.run([&] { ++ran; }).ok());
  const auto failed = w.run([] { throw std::runtime_error("boom"); });
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.error().code, ErrorCode::kInternal);
  EXPECT_NE(failed.error().message.find("boom"), std::string::npos);
  EXPECT_FALSE(w.run([] { throw 42; }).ok());
  EXPECT_TRUE(w.run([&] { ++ran; }).ok());
  EXPECT_EQ(ran, 2);
}

}  // namespace
}  // namespace verbd::storage
