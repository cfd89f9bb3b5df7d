// Room recordings: the .scr framing and its reader at torn tails, the writer's bounds, the HTTP
// and gRPC controls with the record grant, and end to end — two publishers recorded, the server
// SIGKILLed mid-recording, the file read back and replayed into another server.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <set>

#include <grpcpp/grpcpp.h>

#include "server/server_process.h"
#include "splatcast/session.grpc.pb.h"
#include "splatcast/core/motion.h"
#include "splatcast/protocol/recording.h"
#include "splatcast/protocol/token.h"

using namespace splatcast;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

constexpr const char* kSecret = "recording-test-secret-0123456789";

proto::RecordingStart start_record(const std::string& room) {
  proto::RecordingStart s;
  s.set_format_version(protocol::kRecordingVersion);
  s.set_room(room);
  s.set_node_id("test");
  s.set_start_time_us(1'000'000);
  return s;
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct ReadBack {
  std::vector<protocol::Record> records;
  std::string stopped;
};
ReadBack read_back(std::string_view bytes) {
  ReadBack out;
  auto r = protocol::RecordingReader::from_bytes(bytes);
  if (!r) {
    out.stopped = "open: " + r.message();
    return out;
  }
  while (auto rec = (*r)->next()) out.records.push_back(*rec);
  out.stopped = (*r)->stopped();
  return out;
}

std::string token(uint32_t grants, const std::string& room = "*") {
  const int64_t now = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  protocol::TokenClaims c;
  c.identity = "operator";
  c.room = room;
  c.grants = grants;
  c.issued_at = now;
  c.not_before = now;
  c.expires = now + 600;
  return protocol::issue_token(c, kSecret);
}

}  // namespace

// ---- the file format ---------------------------------------------------------------------------

TEST(RecordingFormat, WriterAndReaderRoundTripAndEveryTruncationStopsCleanly) {
  const fs::path path = test::temp_dir("rec-format") / "a.scr";
  fs::remove(path);
  {
    auto w = protocol::RecordingWriter::create(path, start_record("lobby"), {});
    ASSERT_TRUE(w.ok()) << w.message();
    proto::Participant p;
    p.set_participant_id(7);
    p.set_stream_id(7);
    p.set_identity("alice");
    (*w)->append(protocol::RecordType::kJoined, 1'000'100, p);
    for (uint64_t k = 1; k <= 50; ++k) {
      proto::PoseFrame f = test::make_frame(k, 0.01f * static_cast<float>(k));
      f.set_stream_id(7);
      (*w)->append(protocol::RecordType::kFrame, 1'000'100 + static_cast<int64_t>(k) * 1000, f);
    }
    (*w)->close("done");
    EXPECT_EQ((*w)->frames(), 50u);
  }
  // A recording never overwrites.
  EXPECT_FALSE(protocol::RecordingWriter::create(path, start_record("lobby"), {}).ok());
  const std::string bytes = read_all(path);
  auto whole = read_back(bytes);
  EXPECT_EQ(whole.stopped, "");
  ASSERT_EQ(whole.records.size(), 52u);  // joined, 50 frames, end
  EXPECT_EQ(whole.records.front().type, protocol::RecordType::kJoined);
  EXPECT_EQ(whole.records.back().type, protocol::RecordType::kEnd);
  proto::PoseFrame f;
  ASSERT_TRUE(f.ParseFromString(whole.records[10].payload));
  EXPECT_EQ(f.sequence(), 10u);
  EXPECT_EQ(f.pose(), test::make_frame(10, 0.01f * 10.0f).pose());

  // Cut anywhere after the start record: the reader gives the intact prefix and says why it stopped.
  auto info = protocol::summarize_recording(path);
  ASSERT_TRUE(info.ok()) << info.message();
  EXPECT_TRUE(info->complete());
  EXPECT_EQ(info->frames(), 50u);
  const size_t first_record = 16 + 8 + 9 + start_record("lobby").ByteSizeLong();
  std::set<uint64_t> boundaries;  // where each record ends
  {
    auto r = protocol::RecordingReader::from_bytes(bytes);
    ASSERT_TRUE(r.ok());
    boundaries.insert((*r)->offset());
    while ((*r)->next()) boundaries.insert((*r)->offset());
  }
  size_t previous = 0;
  for (size_t cut = first_record; cut < bytes.size(); cut += 7) {
    auto part = read_back(std::string_view(bytes).substr(0, cut));
    ASSERT_LE(part.records.size(), whole.records.size());
    for (size_t i = 0; i < part.records.size(); ++i) {
      ASSERT_EQ(part.records[i].payload, whole.records[i].payload) << "cut at " << cut;
    }
    EXPECT_GE(part.records.size(), previous);
    previous = part.records.size();
    if (boundaries.count(cut)) {
      EXPECT_EQ(part.stopped, "") << "a cut between records is a clean end";
    } else {
      EXPECT_NE(part.stopped.find("torn record"), std::string::npos) << "cut at " << cut << ": " << part.stopped;
    }
  }
  // A damaged byte: the reader stops at that record, never returning what it did not write.
  std::string damaged = bytes;
  damaged[bytes.size() / 2] = static_cast<char>(damaged[bytes.size() / 2] ^ 0x40);
  auto d = read_back(damaged);
  EXPECT_LT(d.records.size(), whole.records.size());
  EXPECT_NE(d.stopped, "");
  for (size_t i = 0; i < d.records.size(); ++i) EXPECT_EQ(d.records[i].payload, whole.records[i].payload);
  // Not a recording at all, or another version: refused with the reason.
  EXPECT_NE(read_back("SPLATPTK").stopped.find("16-byte header"), std::string::npos);
  std::string v2 = bytes;
  v2[8] = 2;
  EXPECT_NE(read_back(v2).stopped.find("version 2"), std::string::npos);
  // A record of a type this build does not know is skipped, not an error.
  std::string extra = bytes + protocol::frame_record(static_cast<protocol::RecordType>(42), 5, "future");
  auto e = read_back(extra);
  EXPECT_EQ(e.stopped, "");
  EXPECT_EQ(e.records.size(), whole.records.size());
}

TEST(RecordingFormat, AFullBufferDropsFramesButNeverEvents) {
  const fs::path path = test::temp_dir("rec-bounded") / "b.scr";
  fs::remove(path);
  protocol::RecordingWriterOptions o;
  o.buffer_bytes = 64 * 1024;
  o.flush_interval = std::chrono::milliseconds(60'000);  // nothing drains while the test fills it
  auto w = protocol::RecordingWriter::create(path, start_record("lobby"), o);
  ASSERT_TRUE(w.ok()) << w.message();
  for (uint64_t k = 1; k <= 2000; ++k) (*w)->append(protocol::RecordType::kFrame, static_cast<int64_t>(k), test::make_frame(k));
  proto::ParticipantLeft left;
  left.set_participant_id(3);
  (*w)->append(protocol::RecordType::kLeft, 3000, left);
  EXPECT_GT((*w)->frames_dropped(), 0u);
  EXPECT_LT((*w)->frames(), 2000u);
  (*w)->close("done");
  auto back = read_back(read_all(path));
  EXPECT_EQ(back.stopped, "");
  ASSERT_GE(back.records.size(), 2u);
  EXPECT_EQ(back.records[back.records.size() - 2].type, protocol::RecordType::kLeft);
  proto::RecordingEnd end;
  ASSERT_TRUE(end.ParseFromString(back.records.back().payload));
  EXPECT_EQ(end.frames_dropped(), (*w)->frames_dropped());
}

// ---- the controls --------------------------------------------------------------------------------

TEST(RecordingControl, HttpNeedsTheRecordGrantAndServesTheFileWithRanges) {
  const auto secret_file = test::temp_dir("rec-secret") / "secret";
  std::ofstream(secret_file) << kSecret << "\n";
  auto server = test::ServerProcess::start("rec-control", {"--secret-file", secret_file.string()});
  ASSERT_TRUE(server && server->http_port) << server->log();
  const uint16_t port = server->http_port;
  auto call = [&](const std::string& method, const std::string& target, const std::string& tok,
                  std::vector<std::pair<std::string, std::string>> headers = {}) {
    if (!tok.empty()) headers.emplace_back("Authorization", "Bearer " + tok);
    auto r = net::http_request("127.0.0.1", port, method, target, headers);
    EXPECT_TRUE(r) << method << " " << target << ": " << r.message();
    return r ? *r : net::HttpResponse{};
  };
  const std::string recorder = token(protocol::kGrantRecord, "studio");
  EXPECT_EQ(call("POST", "/v1/rooms/studio/recording", "").status, 401);
  EXPECT_EQ(call("POST", "/v1/rooms/studio/recording", token(protocol::kGrantPublish | protocol::kGrantSubscribe)).status, 403);
  EXPECT_EQ(call("POST", "/v1/rooms/other/recording", recorder).status, 403) << "a token for another room";
  EXPECT_EQ(call("GET", "/v1/rooms/studio/recording", recorder).status, 405);
  auto started = call("POST", "/v1/rooms/studio/recording", recorder);
  ASSERT_EQ(started.status, 201) << started.body;
  const auto info = nlohmann::json::parse(started.body);
  const std::string id = info["id"];
  EXPECT_TRUE(info["active"].get<bool>());
  EXPECT_EQ(call("POST", "/v1/rooms/studio/recording", recorder).status, 201) << "starting again answers the same recording";

  // A publisher in the recorded room (tokens: publish into "studio").
  net::SessionOptions publisher_options;
  publisher_options.token = token(protocol::kGrantPublish, "studio");
  auto pub = net::connect_websocket("127.0.0.1", port, publisher_options);
  ASSERT_TRUE(pub.ok()) << pub.message();
  proto::ClientMessage join;
  join.mutable_join()->set_room("studio");
  join.mutable_join()->set_avatar_id(test::content_id());
  join.mutable_join()->set_no_subscribe(true);
  ASSERT_TRUE((*pub)->send(join).ok());
  ASSERT_TRUE(net::receive_until(**pub, proto::ServerMessage::kWelcome, 10s));
  for (uint64_t k = 1; k <= 20; ++k) {
    proto::ClientMessage m;
    *m.mutable_frame() = test::make_frame(k);
    ASSERT_TRUE((*pub)->send(m).ok());
    std::this_thread::sleep_for(5ms);
  }
  std::this_thread::sleep_for(300ms);
  // While it records, the listing counts its streams too.
  const auto active = nlohmann::json::parse(call("GET", "/v1/recordings", recorder).body)["recordings"];
  ASSERT_EQ(active.size(), 1u);
  EXPECT_TRUE(active[0]["active"].get<bool>());
  EXPECT_EQ(active[0]["streams"], 1);
  auto stopped = call("DELETE", "/v1/rooms/studio/recording", recorder);
  ASSERT_EQ(stopped.status, 200) << stopped.body;
  EXPECT_EQ(nlohmann::json::parse(stopped.body)["frames"], 20);
  EXPECT_EQ(call("DELETE", "/v1/rooms/studio/recording", recorder).status, 404);

  auto list = call("GET", "/v1/recordings", recorder);
  ASSERT_EQ(list.status, 200) << list.body;
  const auto listed = nlohmann::json::parse(list.body)["recordings"];
  ASSERT_EQ(listed.size(), 1u) << list.body;
  EXPECT_EQ(listed[0]["id"], id);
  EXPECT_EQ(listed[0]["frames"], 20);
  EXPECT_EQ(listed[0]["streams"], 1);
  EXPECT_TRUE(listed[0]["complete"].get<bool>());
  EXPECT_EQ(call("GET", "/v1/recordings", token(protocol::kGrantSubscribe)).status, 403);
  EXPECT_EQ(nlohmann::json::parse(call("GET", "/v1/recordings", token(protocol::kGrantRecord, "elsewhere")).body)["recordings"].size(), 0u)
      << "a token for another room lists nothing of this one";

  const std::string file = read_all(server->dir() / "recordings" / (id + ".scr"));
  auto whole = call("GET", "/v1/recordings/" + id, recorder);
  ASSERT_EQ(whole.status, 200);
  EXPECT_EQ(whole.body, file);
  const std::string etag = whole.header("etag");
  EXPECT_FALSE(etag.empty());
  EXPECT_EQ(call("GET", "/v1/recordings/" + id, recorder, {{"If-None-Match", etag}}).status, 304);
  auto part = call("GET", "/v1/recordings/" + id, recorder, {{"Range", "bytes=16-47"}});
  EXPECT_EQ(part.status, 206);
  EXPECT_EQ(part.body, file.substr(16, 32));
  EXPECT_EQ(part.header("content-range"), fmt::format("bytes 16-47/{}", file.size()));
  auto tail = call("GET", "/v1/recordings/" + id, recorder, {{"Range", "bytes=100-"}});
  EXPECT_EQ(tail.status, 206);
  EXPECT_EQ(tail.body, file.substr(100));
  EXPECT_EQ(call("GET", "/v1/recordings/" + id, recorder, {{"Range", fmt::format("bytes={}-", file.size())}}).status, 416);
  EXPECT_EQ(call("GET", "/v1/recordings/" + id, token(protocol::kGrantRecord, "elsewhere")).status, 403);
  EXPECT_EQ(call("GET", "/v1/recordings/..%2f..%2fsecret", recorder).status, 404);
  EXPECT_EQ(call("GET", "/v1/recordings/nope", recorder).status, 404);
}

// ---- end to end ----------------------------------------------------------------------------------

namespace {

struct Sent {
  std::string identity;
  std::map<uint64_t, proto::PoseFrame> frames;  // by sequence
  std::map<uint64_t, std::chrono::steady_clock::time_point> when;
};

}  // namespace

TEST(RecordingEndToEnd, KilledMidRecordingThenReplayedFaithfully) {
  auto recorder = test::ServerProcess::start("rec-kill", {"--record-rooms", "rehearsal", "--record-fsync-ms", "100"});
  ASSERT_TRUE(recorder && recorder->http_port) << (recorder ? recorder->log() : "");
  // Two publishers, written here so that what was sent is known exactly.
  std::vector<Sent> sent(2);
  std::vector<std::unique_ptr<net::SessionClient>> pubs;
  for (int i = 0; i < 2; ++i) {
    sent[static_cast<size_t>(i)].identity = i == 0 ? "alice" : "bob";
    auto s = net::connect_websocket("127.0.0.1", recorder->http_port, {});
    ASSERT_TRUE(s.ok()) << s.message();
    proto::ClientMessage join;
    join.mutable_join()->set_room("rehearsal");
    join.mutable_join()->set_identity(sent[static_cast<size_t>(i)].identity);
    join.mutable_join()->set_avatar_id(test::content_id());
    join.mutable_join()->set_no_subscribe(true);
    ASSERT_TRUE((*s)->send(join).ok());
    ASSERT_TRUE(net::receive_until(**s, proto::ServerMessage::kWelcome, 10s));
    pubs.push_back(std::move(*s));
  }
  auto walk = core::procedural_motion("walk", 2.0, 30.0);
  auto wave = core::procedural_motion("wave", 2.0, 30.0);
  ASSERT_TRUE(walk.ok() && wave.ok());
  const auto begin = std::chrono::steady_clock::now();
  for (uint64_t k = 1; k <= 75; ++k) {  // 2.5 s at 30 Hz, then the kill
    for (size_t i = 0; i < 2; ++i) {
      core::PoseParams pose = (i == 0 ? *walk : *wave).frames[(k - 1) % 60];
      pose[0] += i == 0 ? -0.6f : 0.6f;
      proto::PoseFrame f;
      protocol::encode_pose(pose, f);
      f.set_sequence(k);
      f.set_capture_time_us(protocol::unix_time_us() - 1500);  // captured a little before it was sent
      proto::ClientMessage m;
      *m.mutable_frame() = f;
      ASSERT_TRUE(pubs[i]->send(m).ok());
      sent[i].frames[k] = f;
      sent[i].when[k] = std::chrono::steady_clock::now();
    }
    std::this_thread::sleep_until(begin + std::chrono::microseconds(33'333 * static_cast<int64_t>(k)));
  }
  const auto killed_at = std::chrono::steady_clock::now();
  recorder->kill_now();

  // Read back: the recording is cut short (no end record) but intact up to where it stops.
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(recorder->dir() / "recordings")) files.push_back(e.path());
  ASSERT_EQ(files.size(), 1u);
  auto reader = protocol::RecordingReader::open(files[0]);
  ASSERT_TRUE(reader.ok()) << reader.message();
  EXPECT_EQ((*reader)->start().room(), "rehearsal");
  std::map<uint32_t, size_t> publisher_of_stream;
  std::map<size_t, std::vector<std::pair<int64_t, proto::PoseFrame>>> recorded;  // by publisher
  bool ended = false;
  while (auto r = (*reader)->next()) {
    if (r->type == protocol::RecordType::kJoined) {
      proto::Participant p;
      ASSERT_TRUE(p.ParseFromString(r->payload));
      publisher_of_stream[p.stream_id()] = p.identity() == "alice" ? 0 : 1;
    } else if (r->type == protocol::RecordType::kFrame) {
      proto::PoseFrame f;
      ASSERT_TRUE(f.ParseFromString(r->payload));
      ASSERT_TRUE(publisher_of_stream.count(f.stream_id())) << "a frame of a stream that never joined";
      recorded[publisher_of_stream[f.stream_id()]].emplace_back(r->time_us, f);
    } else if (r->type == protocol::RecordType::kEnd) {
      ended = true;
    }
  }
  EXPECT_FALSE(ended) << "SIGKILL leaves no end record";
  ASSERT_EQ(recorded.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const auto& rec = recorded[i];
    uint64_t last = 0;
    for (const auto& [t, f] : rec) {
      // Nothing invented: each recorded frame is one that was sent, byte for byte, in order.
      ASSERT_TRUE(sent[i].frames.count(f.sequence())) << "sequence " << f.sequence();
      EXPECT_EQ(f.pose(), sent[i].frames[f.sequence()].pose());
      EXPECT_EQ(f.capture_time_us(), sent[i].frames[f.sequence()].capture_time_us());
      EXPECT_GT(f.sequence(), last);
      last = f.sequence();
    }
    // Every frame sent well before the kill (more than the flush and fsync intervals) is there.
    size_t expected = 0;
    for (const auto& [k, when] : sent[i].when) expected += killed_at - when > 400ms;
    EXPECT_GE(rec.size(), expected) << sent[i].identity;
    EXPECT_EQ(rec.front().second.sequence(), 1u);
    std::printf("%s: %zu of %zu frames recorded before the kill (%zu sent more than 400 ms before it)\n", sent[i].identity.c_str(),
                rec.size(), sent[i].frames.size(), expected);
  }

  // Replay into another server; a viewer there sees the same streams.
  auto player = test::ServerProcess::start("rec-replay", {});
  ASSERT_TRUE(player && player->http_port) << (player ? player->log() : "");
  auto viewer = net::connect_websocket("127.0.0.1", player->http_port, {});
  ASSERT_TRUE(viewer.ok()) << viewer.message();
  proto::ClientMessage join;
  join.mutable_join()->set_room("replay");
  ASSERT_TRUE((*viewer)->send(join).ok());
  ASSERT_TRUE(net::receive_until(**viewer, proto::ServerMessage::kWelcome, 10s));
  auto replay = test::ChildProcess::start({SPLATCAST_PUBLISH_BIN, "--server", fmt::format("ws://127.0.0.1:{}", player->http_port), "--room",
                                           "replay", "--source", files[0].string()},
                                          player->dir() / "replay.log");
  std::map<uint32_t, size_t> replayed_publisher;  // new stream id → publisher
  std::map<size_t, std::vector<std::pair<int64_t, proto::PoseFrame>>> received;
  const size_t total = recorded[0].size() + recorded[1].size();
  size_t got = 0;
  // The player's latest-wins (DESIGN §7) may replace a frame its writer had not sent yet on a loaded
  // machine; such a frame is counted, and only counted frames may be missing.
  auto dropped_at_player = [&] { return static_cast<size_t>(std::max(0.0, test::metric(player->http_port, "splatcast_frames_dropped_total"))); };
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (got < total && std::chrono::steady_clock::now() < deadline) {
    auto m = (*viewer)->receive(200ms);
    if (!m) {
      if (got > 0 && got + dropped_at_player() >= total) break;
      continue;
    }
    if (m->has_participant_joined()) {
      const auto& p = m->participant_joined().participant();
      replayed_publisher[p.stream_id()] = p.identity() == "alice" ? 0 : 1;
    } else if (m->has_frame()) {
      const auto& f = m->frame();
      ASSERT_TRUE(replayed_publisher.count(f.stream_id()));
      received[replayed_publisher[f.stream_id()]].emplace_back(f.capture_time_us() + f.server_delay_us(), f);
      ++got;
    }
  }
  EXPECT_EQ(replay->wait(20s), 0) << replay->log();
  const size_t dropped = dropped_at_player();
  ASSERT_EQ(got + dropped, total) << replay->log();
  // The same frames in the same order with the same bytes, and the same timing: each frame's
  // receipt at the replaying server against its receipt at the recording one, after the
  // replay's constant delay (the median). What is asserted is pacing, not a wall-clock figure a
  // loaded machine can miss: the typical frame lands within 5 ms of its recorded time (the median
  // absolute deviation) and none is off by more than 100 ms, where an unpaced replay or one at the
  // wrong speed is off by a second or more. The measured fidelity is printed.
  // Each stream's frames are the recording's in order, less the frames the player counted as replaced.
  std::vector<int64_t> offsets;
  size_t missing = 0;
  for (size_t i = 0; i < 2; ++i) {
    size_t j = 0;
    for (size_t k = 0; k < recorded[i].size(); ++k) {
      if (j == received[i].size() || received[i][j].second.sequence() != recorded[i][k].second.sequence()) {
        ++missing;
        continue;
      }
      EXPECT_EQ(received[i][j].second.pose(), recorded[i][k].second.pose());
      offsets.push_back(received[i][j].first - recorded[i][k].first);
      ++j;
    }
    EXPECT_EQ(j, received[i].size()) << "frames out of the recording's order";
  }
  EXPECT_EQ(missing, dropped);
  ASSERT_FALSE(offsets.empty());
  std::vector<int64_t> sorted = offsets;
  std::sort(sorted.begin(), sorted.end());
  const int64_t median = sorted[sorted.size() / 2];
  int64_t worst = 0;
  std::vector<int64_t> deviations;
  for (int64_t o : offsets) {
    deviations.push_back(std::llabs(o - median));
    worst = std::max<int64_t>(worst, deviations.back());
  }
  std::sort(deviations.begin(), deviations.end());
  const int64_t typical = deviations[deviations.size() / 2];
  EXPECT_LE(typical, 5000) << "µs from the recorded timing, median absolute deviation";
  EXPECT_LE(worst, 100000) << "µs from the recorded timing, worst frame";
  std::printf("replay: %zu frames, timing within %.2f ms of the recording (median %.2f ms; constant delay %.2f ms)\n",
              offsets.size(), static_cast<double>(worst) / 1000.0, static_cast<double>(typical) / 1000.0,
              static_cast<double>(median) / 1000.0);

  // At --speed 2 the capture times are mapped like the schedule: alice's frames arrive with half
  // the recorded spacing between capture times (to the microsecond of rounding), so a viewer's
  // jitter buffer plays them at 2x too.
  {
    auto fast_viewer = net::connect_websocket("127.0.0.1", player->http_port, {});
    ASSERT_TRUE(fast_viewer.ok()) << fast_viewer.message();
    proto::ClientMessage join2;
    join2.mutable_join()->set_room("replay2x");
    ASSERT_TRUE((*fast_viewer)->send(join2).ok());
    ASSERT_TRUE(net::receive_until(**fast_viewer, proto::ServerMessage::kWelcome, 10s));
    const uint32_t alice_stream = recorded[0].front().second.stream_id();
    auto fast = test::ChildProcess::start({SPLATCAST_PUBLISH_BIN, "--server", fmt::format("ws://127.0.0.1:{}", player->http_port), "--room",
                                            "replay2x", "--source", files[0].string(), "--stream", std::to_string(alice_stream), "--speed",
                                            "2"},
                                           player->dir() / "replay2x.log");
    std::vector<proto::PoseFrame> got2;
    const size_t dropped_before = dropped_at_player();  // as above, counted replacements may be missing
    const auto until = std::chrono::steady_clock::now() + 20s;
    while (got2.size() < recorded[0].size() && std::chrono::steady_clock::now() < until) {
      auto m = (*fast_viewer)->receive(200ms);
      if (m && m->has_frame()) got2.push_back(m->frame());
      if (!m && !got2.empty() && got2.size() + dropped_at_player() - dropped_before >= recorded[0].size()) break;
    }
    EXPECT_EQ(fast->wait(20s), 0) << fast->log();
    ASSERT_EQ(got2.size() + dropped_at_player() - dropped_before, recorded[0].size()) << fast->log();
    std::map<uint64_t, size_t> index_of;  // sequence → index in the recording
    for (size_t k = 0; k < recorded[0].size(); ++k) index_of[recorded[0][k].second.sequence()] = k;
    for (size_t k = 1; k < got2.size(); ++k) {
      ASSERT_TRUE(index_of.count(got2[k].sequence()) && index_of.count(got2[k - 1].sequence()));
      const size_t a = index_of[got2[k - 1].sequence()], b = index_of[got2[k].sequence()];
      ASSERT_LT(a, b) << "frames out of the recording's order";
      const int64_t recorded_gap = recorded[0][b].second.capture_time_us() - recorded[0][a].second.capture_time_us();
      const int64_t replayed_gap = got2[k].capture_time_us() - got2[k - 1].capture_time_us();
      EXPECT_LE(std::llabs(replayed_gap - recorded_gap / 2), 1) << "frame " << b;
    }
  }

  // Offline: the recording rendered to a video at 10 fps, the avatars found by content id.
  const fs::path video = player->dir() / "rehearsal.y4m";
  auto render = test::ChildProcess::start({SPLATCAST_CLIENT_BIN, "--recording", files[0].string(), "--avatars",
                                           (recorder->dir() / "avatars").string(), "-o", video.string(), "--fps", "10",
                                           "--backend", "cpu", "--width", "48", "--height", "48"},
                                          player->dir() / "render.log");
  ASSERT_EQ(render->wait(120s), 0) << render->log();
  const std::string y4m = read_all(video);
  ASSERT_EQ(y4m.rfind("YUV4MPEG2 W48 H48 F10000:1000", 0), 0u) << y4m.substr(0, 64);
  size_t images = 0;
  for (size_t at = y4m.find("FRAME\n"); at != std::string::npos; at = y4m.find("FRAME\n", at + 1)) ++images;
  const double seconds = static_cast<double>(recorded[0].back().first - recorded[0].front().first) * 1e-6;
  EXPECT_NEAR(static_cast<double>(images), seconds * 10 + 1, 2.0) << render->log();
  const size_t image_bytes = 3 * 48 * 48;
  ASSERT_GE(y4m.size(), 2 * image_bytes);
  const std::string first = y4m.substr(y4m.find("FRAME\n") + 6, image_bytes);
  const std::string last = y4m.substr(y4m.size() - image_bytes);
  EXPECT_NE(first, last) << "the avatars move";
  EXPECT_NE(first.find_first_not_of(first[0]), std::string::npos) << "not a blank image";

  // The same room on Vulkan (every avatar decoded on the GPU into one cloud, the exact tile path):
  // the video matches the CPU reference's frame for frame.
  const fs::path gpu_video = player->dir() / "rehearsal-vk.y4m";
  // (Through env: Mesa's lavapipe leaks a few bytes from code unloaded before LeakSanitizer runs,
  // as the Vulkan test suites note in tests/CMakeLists.txt; ASan itself stays on.)
  auto gpu_render = test::ChildProcess::start({"/usr/bin/env", "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1", SPLATCAST_CLIENT_BIN, "--recording", files[0].string(), "--avatars",
                                               (recorder->dir() / "avatars").string(), "-o", gpu_video.string(), "--fps", "10",
                                               "--backend", "vulkan", "--raster", "tiles", "--width", "48", "--height", "48"},
                                              player->dir() / "render-vk.log");
  ASSERT_EQ(gpu_render->wait(120s), 0) << gpu_render->log();
  const std::string gpu_y4m = read_all(gpu_video);
  ASSERT_EQ(gpu_y4m.size(), y4m.size()) << gpu_render->log();
  double squared = 0;
  for (size_t i = 0; i < y4m.size(); ++i) {
    const double d = static_cast<double>(static_cast<uint8_t>(y4m[i])) - static_cast<uint8_t>(gpu_y4m[i]);
    squared += d * d;
  }
  const double psnr = squared == 0 ? 99.0 : 10 * std::log10(255.0 * 255.0 * static_cast<double>(y4m.size()) / squared);
  EXPECT_GE(psnr, 40.0) << gpu_render->log();
}

TEST(RecordingControl, TheRecordRpcStartsAndStops) {
  auto server = test::ServerProcess::start("rec-grpc", {});
  ASSERT_TRUE(server && server->http_port) << (server ? server->log() : "");
  auto channel = grpc::CreateChannel(fmt::format("127.0.0.1:{}", server->grpc_port), grpc::InsecureChannelCredentials());
  auto stub = proto::Splatcast::NewStub(channel);
  auto call = [&](const std::string& room, bool stop, proto::RecordingInfo& info) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 10s);
    proto::RecordRequest request;
    request.set_room(room);
    request.set_stop(stop);
    return stub->Record(&context, request, &info);
  };
  proto::RecordingInfo info;
  ASSERT_TRUE(call("booth", false, info).ok());
  EXPECT_TRUE(info.active());
  EXPECT_EQ(info.room(), "booth");
  const std::string id = info.id();
  ASSERT_TRUE(call("booth", true, info).ok());
  EXPECT_FALSE(info.active());
  EXPECT_TRUE(info.complete());
  EXPECT_EQ(info.id(), id);
  EXPECT_EQ(call("booth", true, info).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(call("bad/room", false, info).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  auto summary = protocol::summarize_recording(server->dir() / "recordings" / (id + ".scr"));
  ASSERT_TRUE(summary.ok()) << summary.message();
  EXPECT_TRUE(summary->complete());
  EXPECT_EQ(summary->frames(), 0u);
}
