// The payloads of the WAL's records and of the session files (record_log.h,
// versions 3 and 2): a session's JSON record with the log sequence number
// (lsn) the WAL gave it, and in the WAL the number of its session ("s-12":
// 12). Lsns start at 1 and grow by one per record across the daemon's life;
// 0 means "before every WAL record" (a session log from before the WAL).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace sigmad::server {

// `Text`: std::string, or std::string_view viewing the payload's bytes
// (which the caller keeps).
template <typename Text>
struct BasicLsnRecord {
  std::uint64_t lsn = 0;
  Text json;
};
using LsnRecord = BasicLsnRecord<std::string>;
using LsnView = BasicLsnRecord<std::string_view>;

template <typename Text>
struct BasicWalRecord {
  std::uint64_t lsn = 0;
  std::uint64_t session = 0;
  Text json;
};
using WalRecord = BasicWalRecord<std::string>;
using WalView = BasicWalRecord<std::string_view>;

// lsn u64 | session u64 | JSON.
std::string EncodeWalPayload(std::uint64_t lsn, std::uint64_t session,
                             std::string_view json);
// nullopt when the payload is too short to hold the two numbers.
std::optional<WalRecord> DecodeWalPayload(std::string_view payload);
std::optional<WalView> ViewWalPayload(std::string_view payload);

// lsn u64 | JSON.
std::string EncodeLsnPayload(std::uint64_t lsn, std::string_view json);
std::string EncodeLsnPayload(const LsnRecord& record);
std::optional<LsnRecord> DecodeLsnPayload(std::string_view payload);
std::optional<LsnView> ViewLsnPayload(std::string_view payload);

// Decodes every payload of a session file; nullopt if one is too short.
std::optional<std::vector<LsnRecord>> DecodeLsnPayloads(
    const std::vector<std::string>& payloads);

}  // namespace sigmad::server
