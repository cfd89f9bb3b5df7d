// Room recordings (.scr, docs/recording.md): an append-only file of a room's frames and events,
// written through a bounded buffer with fsync at intervals, read back record by record — a crash
// loses at most the buffered tail, and the reader stops cleanly at a torn or damaged record.
//
// Layout (little-endian): a 16-byte header — magic "SPLATREC", u32 format version (1), u32
// header size (16) — then records: u32 body length L (9 ≤ L ≤ 65536), u32 CRC-32 (zlib) of the
// body, and the body: u8 type, i64 time (µs since the epoch, the recording node's clock when it
// recorded the record), then a protobuf payload of the type's message. The first record is a
// start; an end record closes a recording that finished cleanly.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <istream>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>

#include "splatcast/core/result.h"
#include "splatcast/session.pb.h"

namespace splatcast::protocol {

inline constexpr char kRecordingMagic[8] = {'S', 'P', 'L', 'A', 'T', 'R', 'E', 'C'};
inline constexpr uint32_t kRecordingVersion = 1;
inline constexpr size_t kRecordingHeaderBytes = 16;
inline constexpr size_t kRecordBodyMinBytes = 9;
inline constexpr size_t kRecordBodyMaxBytes = 65536;
inline constexpr const char* kRecordingExtension = ".scr";

enum class RecordType : uint8_t {
  kStart = 1,    // RecordingStart
  kPresent = 2,  // Participant: in the room when the recording started
  kJoined = 3,   // Participant
  kLeft = 4,     // ParticipantLeft
  kFrame = 5,    // PoseFrame: stream id, sequence, capture time, server delay (receipt), pose
  kEnd = 6,      // RecordingEnd
};

struct Record {
  RecordType type = RecordType::kStart;
  int64_t time_us = 0;
  std::string payload;  // the message's protobuf bytes
};

/// Reads a recording record by record. Records of unknown types (a later minor addition) are
/// skipped; the first record that is cut short, fails its CRC or does not parse ends the reading,
/// with stopped() saying where and why — everything before it is intact.
class RecordingReader {
 public:
  static core::Result<std::unique_ptr<RecordingReader>> open(const std::filesystem::path& path);
  /// Over bytes already in memory (tests, fuzzing). `bytes` must outlive the reader.
  static core::Result<std::unique_ptr<RecordingReader>> from_bytes(std::string_view bytes);

  const proto::RecordingStart& start() const { return start_; }
  /// The next record, nullopt at the end of what is intact.
  std::optional<Record> next();
  /// Empty after a clean end (the file's end, after or without an end record); else the reason.
  const std::string& stopped() const { return stopped_; }
  uint64_t offset() const { return offset_; }  // bytes consumed: the intact prefix once done

 private:
  explicit RecordingReader(std::unique_ptr<std::istream> in) : in_(std::move(in)) {}
  core::Status read_header();
  std::unique_ptr<std::istream> in_;
  std::string storage_;
  proto::RecordingStart start_;
  std::string stopped_;
  uint64_t offset_ = 0;
  bool done_ = false;
};

/// A whole recording's summary (reads it through). Also what GET /v1/recordings lists.
core::Result<proto::RecordingInfo> summarize_recording(const std::filesystem::path& path);

struct RecordingWriterOptions {
  size_t buffer_bytes = 4u << 20;                 // queued, not yet written; frames past it are dropped
  std::chrono::milliseconds flush_interval{100};  // how often the queue goes to the file
  std::chrono::milliseconds fsync_interval{1000}; // how often the file is made durable
};

/// Appends records to a new file from any thread (append never blocks on the disk); a writer
/// thread drains the queue every flush interval and fsyncs every fsync interval.
class RecordingWriter {
 public:
  /// Creates `path` (never overwrites), writes the header and the start record durably.
  static core::Result<std::unique_ptr<RecordingWriter>> create(const std::filesystem::path& path, const proto::RecordingStart& start,
                                                               RecordingWriterOptions options = {});
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  /// Queues a record. Frames are dropped (and counted) while the queue is full; events (joins,
  /// leaves) always go in, so a replay never loses who was there.
  void append(RecordType type, int64_t time_us, const google::protobuf::MessageLite& message);
  /// Writes the end record, drains, fsyncs, closes. Idempotent.
  void close(const std::string& reason);

  const std::filesystem::path& path() const { return path_; }
  uint64_t frames() const { return frames_.load(); }
  uint64_t frames_dropped() const { return frames_dropped_.load(); }
  uint64_t bytes_written() const { return bytes_written_.load(); }
  /// Distinct pose streams among the frames queued so far.
  uint32_t streams() const;
  /// The first write error, after which nothing more is written; empty while healthy.
  std::string error() const;

 private:
  RecordingWriter(std::filesystem::path path, int fd, RecordingWriterOptions options);
  void run();
  std::string write_all(const std::string& bytes);  // empty, or what failed

  const std::filesystem::path path_;
  const int fd_;
  const RecordingWriterOptions options_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::string queue_;
  bool closing_ = false;
  bool closed_ = false;
  std::string error_;
  std::set<uint32_t> streams_;  // stream ids of the frames queued (guarded by mu_)
  std::atomic<uint64_t> frames_{0}, frames_dropped_{0}, bytes_written_{0};
  std::thread thread_;
};

/// One record's bytes (length, CRC, body), as the writer frames them; for tests and tools.
std::string frame_record(RecordType type, int64_t time_us, std::string_view payload);
/// A recording id is safe as a file stem: [A-Za-z0-9._-], 1..128 characters, not starting with '.'.
bool valid_recording_id(std::string_view id);

}  // namespace splatcast::protocol
