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

std::optional<WalView> ViewWalPayload(std::string_view payload) {
  if (payload.size() < 16) return std::nullopt;
  return WalView{GetLittleEndian<std::uint64_t>(payload, 0),
                 GetLittleEndian<std::uint64_t>(payload, 8),
                 payload.substr(16)};
}

std::optional<WalRecord> DecodeWalPayload(std::string_view payload) {
  const std::optional<WalView> view = ViewWalPayload(payload);
  if (!view) return std::nullopt;
  return WalRecord{view->lsn, view->session, std::string(view->json)};
}

std::string EncodeLsnPayload(std::uint64_t lsn, std::string_view json) {
  std::string out;
  out.reserve(8 + json.size());
  PutLittleEndian(out, lsn);
  out.append(json);
  return out;
}

std::string EncodeLsnPayload(const LsnRecord& record) {
  return EncodeLsnPayload(record.lsn, record.json);
}

std::optional<LsnView> ViewLsnPayload(std::string_view payload) {
  if (payload.size() < 8) return std::nullopt;
  return LsnView{GetLittleEndian<std::uint64_t>(payload, 0), payload.substr(8)};
}

std::optional<LsnRecord> DecodeLsnPayload(std::string_view payload) {
  const std::optional<LsnView> view = ViewLsnPayload(payload);
  if (!view) return std::nullopt;
  return LsnRecord{view->lsn, std::string(view->json)};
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
