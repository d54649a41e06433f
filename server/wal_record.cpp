#include "wal_record.h"

#include "byte_order.h"

namespace sigmad::server {

std::string EncodeWalPayload(std::uint64_t lsn, std::uint64_t session,
                             std::string_view json) {
  std::string out;
  out.reserve(16 + json.size());
  PutLittleEndian(out, lsn);
  PutLittleEndian(out, session);
  out.append(json);
  return out;
}

std::optional<WalRecord> DecodeWalPayload(std::string_view payload) {
  if (payload.size() < 16) return std::nullopt;
  return WalRecord{GetLittleEndian<std::uint64_t>(payload, 0),
                   GetLittleEndian<std::uint64_t>(payload, 8),
                   std::string(payload.substr(16))};
}

std::string EncodeLsnPayload(const LsnRecord& record) {
  std::string out;
  out.reserve(8 + record.json.size());
  PutLittleEndian(out, record.lsn);
  out.append(record.json);
  return out;
}

std::optional<LsnRecord> DecodeLsnPayload(std::string_view payload) {
  if (payload.size() < 8) return std::nullopt;
  return LsnRecord{GetLittleEndian<std::uint64_t>(payload, 0),
                   std::string(payload.substr(8))};
}

std::optional<std::vector<LsnRecord>> DecodeLsnPayloads(
    const std::vector<std::string>& payloads) {
  std::vector<LsnRecord> out;
  out.reserve(payloads.size());
  for (const std::string& payload : payloads) {
    std::optional<LsnRecord> record = DecodeLsnPayload(payload);
    if (!record) return std::nullopt;
    out.push_back(std::move(*record));
  }
  return out;
}

}  // namespace sigmad::server
