#include "session_file.h"

#include <string>
#include <utility>

#include "sigmad/error.h"

namespace sigmad::server {

SessionFile::SessionFile(std::filesystem::path path, bool sync,
                         std::optional<std::uint64_t> bytes,
                         std::uint64_t covered, std::uint32_t version)
    : path_(std::move(path)),
      sync_(sync),
      bytes_(bytes),
      covered_(covered),
      version_(version) {}

std::uint64_t SessionFile::covered() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return covered_;
}

void SessionFile::Replace(std::string_view json, std::uint64_t lsn) {
  const std::string payload = EncodeLsnPayload({lsn, std::string(json)});
  std::lock_guard<std::mutex> lock(mutex_);
  bytes_ =
      ReplaceLogFile(path_, std::span(&payload, 1), sync_, kSessionFileVersion)
          ->bytes();
  covered_ = std::max(covered_, lsn);
  version_ = kSessionFileVersion;
}

void SessionFile::Fold(std::span<const LsnRecord> records, bool* created) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> payloads;
  std::uint64_t last = covered_;
  for (const LsnRecord& record : records) {
    if (record.lsn <= last) continue;
    payloads.push_back(EncodeLsnPayload(record));
    last = record.lsn;
  }
  if (payloads.empty()) return;
  if (!bytes_) {
    bytes_ = ReplaceLogFile(path_, payloads, sync_, kSessionFileVersion,
                            /*sync_directory=*/false)
                 ->bytes();
    *created = true;
    version_ = kSessionFileVersion;
  } else {
    std::shared_ptr<LogWriter> writer = LogWriter::Open(path_, *bytes_);
    // Records of the newer format may follow: say so first.
    if (version_ != kSessionFileVersion)
      writer->SetVersion(kSessionFileVersion);
    for (const std::string& payload : payloads) writer->Append(payload);
    if (sync_) writer->Sync();
    bytes_ = writer->bytes();
    version_ = kSessionFileVersion;
  }
  covered_ = last;
}

std::vector<LsnRecord> SessionFile::Read() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!bytes_) return {};
  const LogContents contents = ReadLogFile(path_, kSessionFileVersion);
  if (contents.corruption) {
    throw IoError(path_.string() + " is damaged at " + *contents.corruption);
  }
  std::optional<std::vector<LsnRecord>> records =
      DecodeLsnPayloads(contents.records);
  if (!records) throw IoError(path_.string() + ": a record is too short");
  return std::move(*records);
}

void SessionFile::Detach() {
  std::lock_guard<std::mutex> lock(mutex_);
  bytes_.reset();
}

}  // namespace sigmad::server
