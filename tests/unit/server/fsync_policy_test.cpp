// The --fsync policy names.
#include "fsync_policy.h"

#include <gtest/gtest.h>

namespace sigmad::server {
namespace {

TEST(FsyncPolicyTest, NamesRoundTrip) {
  for (FsyncPolicy p : {FsyncPolicy::kAlways, FsyncPolicy::kBatch,
                        FsyncPolicy::kInterval, FsyncPolicy::kNone}) {
    EXPECT_EQ(ParseFsyncPolicy(FsyncPolicyName(p)), p);
  }
  EXPECT_EQ(std::string(FsyncPolicyName(FsyncPolicy::kInterval)), "interval");
  EXPECT_FALSE(ParseFsyncPolicy("sometimes"));
  EXPECT_FALSE(ParseFsyncPolicy(""));
}

}  // namespace
}  // namespace sigmad::server
