#include "base/status.h"

#include <gtest/gtest.h>

namespace scalestudy::base {
namespace {

TEST(StatusTest, OkHasNoCodeFieldOrMessage) {
  const Status ok = Status::Ok();
  EXPECT_TRUE(ok.ok());
  EXPECT_EQ(ok.code(), StatusCode::kOk);
  EXPECT_TRUE(ok.field().empty());
  EXPECT_TRUE(ok.message().empty());
}

TEST(StatusTest, EachErrorKeepsItsCodeFieldMessageAndDetail) {
  const Status invalid = Status::InvalidArgument("response.value", "must be within [-1, 1]");
  EXPECT_FALSE(invalid.ok());
  EXPECT_EQ(invalid.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(invalid.field(), "response.value");
  EXPECT_EQ(invalid.message(), "must be within [-1, 1]");
  EXPECT_EQ(Status::NotFound("token", "x").code(), StatusCode::kNotFound);
  EXPECT_EQ(Status::PermissionDenied("", "x").code(), StatusCode::kPermissionDenied);
  EXPECT_EQ(Status::TooManyRequests("", "x").code(), StatusCode::kTooManyRequests);
  EXPECT_EQ(Status::Unavailable("x").code(), StatusCode::kUnavailable);
  EXPECT_EQ(Status::Internal("x").code(), StatusCode::kInternal);
  EXPECT_EQ(Status::Error("x").code(), StatusCode::kInternal);
  struct Current {
    int step = 0;
  };
  const Status conflict = Status::Conflict("step_id", "answered").WithDetail(Current{1});
  EXPECT_EQ(conflict.code(), StatusCode::kConflict);
  ASSERT_NE(conflict.detail<Current>(), nullptr);
  EXPECT_EQ(conflict.detail<Current>()->step, 1);
  EXPECT_EQ(conflict.detail<int>(), nullptr);  // a detail is read as the type it was given
  const Status without = Status::Conflict("step_id", "answered");
  EXPECT_EQ(without.detail<Current>(), nullptr);
  EXPECT_EQ(ToString(StatusCode::kTooManyRequests), "too_many_requests");
}

TEST(StatusTest, StatusOrHoldsAValueOrTheError) {
  StatusOr<int> value = 3;
  ASSERT_TRUE(value.ok());
  EXPECT_EQ(*value, 3);
  EXPECT_TRUE(value.status().ok());
  StatusOr<int> error = Status::NotFound("id", "no such id");
  ASSERT_FALSE(error.ok());
  EXPECT_EQ(error.status().field(), "id");
}

}  // namespace
}  // namespace scalestudy::base
