#include "fsync_policy.h"

namespace sigmad::server {

const char* FsyncPolicyName(FsyncPolicy policy) {
  switch (policy) {
    case FsyncPolicy::kAlways:
      return "always";
    case FsyncPolicy::kBatch:
      return "batch";
    case FsyncPolicy::kInterval:
      return "interval";
    case FsyncPolicy::kNone:
      return "none";
  }
  return "?";
}

std::optional<FsyncPolicy> ParseFsyncPolicy(std::string_view name) {
  for (FsyncPolicy policy : {FsyncPolicy::kAlways, FsyncPolicy::kBatch,
                             FsyncPolicy::kInterval, FsyncPolicy::kNone}) {
    if (name == FsyncPolicyName(policy)) return policy;
  }
  return std::nullopt;
}

}  // namespace sigmad::server
