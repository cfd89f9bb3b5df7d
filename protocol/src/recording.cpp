// Room recordings: the record framing, the reader that stops at a torn tail, the writer thread.
#include "splatcast/protocol/recording.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include "splatcast/protocol/protocol.h"

namespace splatcast::protocol {
namespace {

void put_u32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xff);
}
void put_i64(std::string& out, int64_t v) {
  const auto u = static_cast<uint64_t>(v);
  for (int i = 0; i < 8; ++i) out += static_cast<char>((u >> (8 * i)) & 0xff);
}
uint32_t get_u32(const char* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}
int64_t get_i64(const char* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return static_cast<int64_t>(v);
}
uint32_t crc_of(std::string_view bytes) {
  return static_cast<uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

std::string header_bytes() {
  std::string h(kRecordingMagic, sizeof(kRecordingMagic));
  put_u32(h, kRecordingVersion);
  put_u32(h, static_cast<uint32_t>(kRecordingHeaderBytes));
  return h;
}

// The payload parses as its type's message (unknown types are not checked).
bool payload_parses(RecordType type, const std::string& payload) {
  switch (type) {
    case RecordType::kStart: return proto::RecordingStart().ParseFromString(payload);
    case RecordType::kPresent:
    case RecordType::kJoined: return proto::Participant().ParseFromString(payload);
    case RecordType::kLeft: return proto::ParticipantLeft().ParseFromString(payload);
    case RecordType::kFrame: return proto::PoseFrame().ParseFromString(payload);
    case RecordType::kEnd: return proto::RecordingEnd().ParseFromString(payload);
  }
  return true;
}

}  // namespace

std::string frame_record(RecordType type, int64_t time_us, std::string_view payload) {
  std::string body;
  body.reserve(9 + payload.size());
  body += static_cast<char>(type);
  put_i64(body, time_us);
  body.append(payload);
  std::string out;
  out.reserve(8 + body.size());
  put_u32(out, static_cast<uint32_t>(body.size()));
  put_u32(out, crc_of(body));
  out += body;
  return out;
}

bool valid_recording_id(std::string_view id) {
  if (id.empty() || id.size() > 128 || id[0] == '.') return false;
  for (char c : id) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) return false;
  }
  return true;
}

// ---- reader --------------------------------------------------------------------------------------

core::Result<std::unique_ptr<RecordingReader>> RecordingReader::open(const std::filesystem::path& path) {
  auto in = std::make_unique<std::ifstream>(path, std::ios::binary);
  if (!*in) return core::make_error("{}: cannot open: {}", path.string(), std::strerror(errno));
  std::unique_ptr<RecordingReader> r(new RecordingReader(std::move(in)));
  if (auto s = r->read_header(); !s) return core::make_error("{}: {}", path.string(), s.message());
  return r;
}

core::Result<std::unique_ptr<RecordingReader>> RecordingReader::from_bytes(std::string_view bytes) {
  auto in = std::make_unique<std::istringstream>(std::string(bytes));
  std::unique_ptr<RecordingReader> r(new RecordingReader(std::move(in)));
  if (auto s = r->read_header(); !s) return s.error();
  return r;
}

core::Status RecordingReader::read_header() {
  char h[kRecordingHeaderBytes];
  in_->read(h, sizeof(h));
  if (in_->gcount() != static_cast<std::streamsize>(sizeof(h))) return core::make_error("not a recording: shorter than its 16-byte header");
  if (std::memcmp(h, kRecordingMagic, sizeof(kRecordingMagic)) != 0) return core::make_error("not a recording (no SPLATREC magic)");
  const uint32_t version = get_u32(h + 8);
  if (version != kRecordingVersion) return core::make_error("recording format version {} (this build reads {})", version, kRecordingVersion);
  if (get_u32(h + 12) != kRecordingHeaderBytes) return core::make_error("recording header size {} (expected 16)", get_u32(h + 12));
  offset_ = kRecordingHeaderBytes;
  auto first = next();
  if (!first || first->type != RecordType::kStart) {
    return core::make_error("recording has no start record{}", stopped_.empty() ? "" : " (" + stopped_ + ")");
  }
  if (!start_.ParseFromString(first->payload)) return core::make_error("recording start record does not parse");
  return core::ok_status();
}

std::optional<Record> RecordingReader::next() {
  while (!done_) {
    char head[8];
    in_->read(head, sizeof(head));
    const auto got = in_->gcount();
    if (got == 0) {
      done_ = true;  // the clean end
      break;
    }
    auto stop = [&](std::string why) {
      stopped_ = fmt::format("stopped at byte {}: {}", offset_, why);
      done_ = true;
    };
    if (got < 8) {
      stop(fmt::format("a torn record ({} of its 8 header bytes)", got));
      break;
    }
    const uint32_t length = get_u32(head);
    const uint32_t crc = get_u32(head + 4);
    if (length < kRecordBodyMinBytes || length > kRecordBodyMaxBytes) {
      stop(fmt::format("a record length of {} bytes (9..65536)", length));
      break;
    }
    storage_.resize(length);
    in_->read(storage_.data(), length);
    if (in_->gcount() != static_cast<std::streamsize>(length)) {
      stop(fmt::format("a torn record ({} of {} bytes)", in_->gcount(), length));
      break;
    }
    if (crc_of(storage_) != crc) {
      stop("a record whose CRC does not match (a torn or damaged write)");
      break;
    }
    Record r;
    r.type = static_cast<RecordType>(storage_[0]);
    r.time_us = get_i64(storage_.data() + 1);
    r.payload.assign(storage_, 9);
    if (!payload_parses(r.type, r.payload)) {
      stop(fmt::format("a record of type {} whose payload does not parse", static_cast<int>(r.type)));
      break;
    }
    offset_ += 8 + length;
    if (static_cast<uint8_t>(r.type) < 1 || static_cast<uint8_t>(r.type) > 6) continue;  // unknown: skipped
    return r;
  }
  return std::nullopt;
}

core::Result<proto::RecordingInfo> summarize_recording(const std::filesystem::path& path) {
  auto reader = RecordingReader::open(path);
  if (!reader) return reader.error();
  proto::RecordingInfo info;
  info.set_id(path.stem().string());
  info.set_url("/v1/recordings/" + path.stem().string());
  info.set_room((*reader)->start().room());
  info.set_node_id((*reader)->start().node_id());
  info.set_start_time_us((*reader)->start().start_time_us());
  info.set_end_time_us((*reader)->start().start_time_us());
  std::set<uint32_t> streams;
  uint64_t frames = 0;
  proto::PoseFrame frame;
  while (auto r = (*reader)->next()) {
    info.set_end_time_us(std::max(info.end_time_us(), r->time_us));
    if (r->type == RecordType::kFrame && frame.ParseFromString(r->payload)) {
      ++frames;
      streams.insert(frame.stream_id());
    } else if (r->type == RecordType::kEnd) {
      proto::RecordingEnd end;
      if (end.ParseFromString(r->payload)) {
        info.set_complete(true);
        info.set_frames_dropped(end.frames_dropped());
      }
    }
  }
  info.set_frames(frames);
  info.set_streams(static_cast<uint32_t>(streams.size()));
  info.set_stopped((*reader)->stopped());
  std::error_code ec;
  info.set_size_bytes(std::filesystem::file_size(path, ec));
  return info;
}

// ---- writer --------------------------------------------------------------------------------------

core::Result<std::unique_ptr<RecordingWriter>> RecordingWriter::create(const std::filesystem::path& path, const proto::RecordingStart& start,
                                                                       RecordingWriterOptions options) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return core::make_error("{}: cannot create: {}", path.string(), std::strerror(errno));
  std::unique_ptr<RecordingWriter> w(new RecordingWriter(path, fd, options));
  const std::string first = header_bytes() + frame_record(RecordType::kStart, start.start_time_us(), start.SerializeAsString());
  std::string why = w->write_all(first);
  if (why.empty() && ::fsync(fd) != 0) why = fmt::format("fsync failed: {}", std::strerror(errno));
  if (!why.empty()) {
    w->close("could not start");
    std::error_code ec;
    std::filesystem::remove(path, ec);
    return core::make_error("{}: cannot write: {}", path.string(), why);
  }
  // The directory entry too, so the file survives a crash of the machine.
  if (const int dir = ::open(path.parent_path().empty() ? "." : path.parent_path().c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dir >= 0) {
    (void)::fsync(dir);
    ::close(dir);
  }
  w->thread_ = std::thread([raw = w.get()] { raw->run(); });
  return w;
}

RecordingWriter::RecordingWriter(std::filesystem::path path, int fd, RecordingWriterOptions options)
    : path_(std::move(path)), fd_(fd), options_(options) {}

RecordingWriter::~RecordingWriter() { close("the server stopped"); }

std::string RecordingWriter::error() const {
  std::lock_guard lock(mu_);
  return error_;
}

std::string RecordingWriter::write_all(const std::string& bytes) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return fmt::format("write failed: {}", n < 0 ? std::strerror(errno) : "no space written");
    done += static_cast<size_t>(n);
  }
  bytes_written_.fetch_add(bytes.size());
  return {};
}

void RecordingWriter::append(RecordType type, int64_t time_us, const google::protobuf::MessageLite& message) {
  std::string record = frame_record(type, time_us, message.SerializeAsString());
  std::lock_guard lock(mu_);
  if (closing_ || !error_.empty()) return;
  if (type == RecordType::kFrame) {
    if (queue_.size() + record.size() > options_.buffer_bytes) {
      frames_dropped_.fetch_add(1);
      return;
    }
    frames_.fetch_add(1);
    if (const auto* frame = dynamic_cast<const proto::PoseFrame*>(&message)) streams_.insert(frame->stream_id());
  }
  queue_ += record;
}

uint32_t RecordingWriter::streams() const {
  std::lock_guard lock(mu_);
  return static_cast<uint32_t>(streams_.size());
}

void RecordingWriter::run() {
  auto last_sync = std::chrono::steady_clock::now();
  bool unsynced = false;
  std::unique_lock lock(mu_);
  for (;;) {
    cv_.wait_for(lock, options_.flush_interval, [&] { return closing_; });
    std::string batch;
    batch.swap(queue_);
    const bool closing = closing_;
    lock.unlock();
    std::string failed;
    if (!batch.empty()) {
      failed = write_all(batch);
      unsynced = true;
    }
    const auto now = std::chrono::steady_clock::now();
    if (failed.empty() && unsynced && (closing || now - last_sync >= options_.fsync_interval)) {
      if (::fsync(fd_) != 0) failed = fmt::format("fsync failed: {}", std::strerror(errno));
      last_sync = now;
      unsynced = false;
    }
    lock.lock();
    if (!failed.empty()) {
      error_ = failed;
      spdlog::error("recording {}: {}; the recording stops here", path_.string(), error_);
      queue_.clear();
      return;
    }
    if (closing && queue_.empty()) return;
  }
}

void RecordingWriter::close(const std::string& reason) {
  {
    std::lock_guard lock(mu_);
    if (closed_) return;
    closed_ = true;
    if (error_.empty() && thread_.joinable()) {
      proto::RecordingEnd end;
      end.set_end_time_us(unix_time_us());
      end.set_frames(frames_.load());
      end.set_frames_dropped(frames_dropped_.load());
      end.set_reason(reason);
      queue_ += frame_record(RecordType::kEnd, end.end_time_us(), end.SerializeAsString());
    }
    closing_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  ::close(fd_);
}

}  // namespace splatcast::protocol
