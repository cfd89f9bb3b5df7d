// splatcast-client: the native viewer. Joins a room, fetches each participant's model once
// (verified by SHA-256, cached on disk by content id), receives pose frames and renders them —
// with the Vulkan renderer when a device is there, else the CPU reference — to a PNG sequence or
// a .y4m video. Prints latency, drop and byte statistics.
// Exit codes: 0 done, 1 refused / failed, 2 bad usage.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "splatcast/core/decoder.h"
#include "splatcast/core/file_io.h"
#include "splatcast/core/image.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/rasterizer.h"
#include "splatcast/net/client.h"
#include "splatcast/net/model_fetch.h"
#include "splatcast/protocol/pose_coding.h"
#include "splatcast/protocol/protocol.h"
#include "splatcast/protocol/recording.h"
#include "splatcast/cli/command.h"
#include "splatcast/vk/renderer.h"

namespace fs = std::filesystem;
using namespace splatcast;
using cli::UsageError;

namespace {

constexpr const char* kHelp = R"(splatcast-client — watch a Splatcast room natively.

usage: splatcast-client --server URL --room ROOM [flags]
       splatcast-client --recording FILE.scr (--avatars DIR | --http URL) -o OUT [flags]

  --server URL[,URL…]  ws://host:port or grpc://host:port; several nodes of one deployment are
                     tried in turn, and a lost connection moves to the next with backoff
  --http URL         where models are fetched (default: the --server host:port; needed for grpc://)
  --room ROOM        the room to join
  --token TOKEN      access token (or $SPLATCAST_TOKEN)
  --cache DIR        model cache by content id (default $XDG_CACHE_HOME/splatcast or ~/.cache/splatcast)
  --frames N         stop after rendering N frames (default 30; 0: only count frames for --duration)
  --duration SECS    stop after this long in any case (default 60)
  --every K          render every K-th received frame (default 1)
  -o, --output PATH  frames as PATH_0000.png ..., or one video when PATH ends in .y4m
                     (default: no images, statistics only)
  --backend B        auto (Vulkan if a device is there), vulkan or cpu (default auto)
  --raster P         vulkan: quads (the raster pipeline, default) or tiles (compute; exact to the CPU reference)
  --width W --height H   image size (default 512 x 512)
  --recording FILE   render a room recording (.scr) offline instead of joining a room: the room
                     as it stood every 1/--fps seconds of the recording, to -o (PNGs or .y4m)
  --avatars DIR      with --recording: the recorded avatars' .sca files, found by content id
                     (else they are fetched from --http, through the cache)
  --fps N            with --recording: frames per second of the output (default 30)
  --azimuth DEG      camera orbit angle (default 0: the avatars' front)
  --whole-models     render an avatar only once its whole model has arrived (default: a packed
                     model's levels are rendered as they arrive, coarse first, then refined)
  --pose-coding C    how the server writes poses: delta (fixed point, key frames and deltas,
                     ~70 bytes a frame; default) or f16 (every frame whole, ~190 bytes)

Latency printed: capture→receipt (publisher clock vs this clock: exact on one machine) and
server→receipt corrected by the clock offset estimated from ping/pong.
)";

// YUV4MPEG2 4:4:4 (BT.601, limited range), a video any player or ffmpeg reads.
class Y4mWriter {
 public:
  core::Status open(const fs::path& path, int width, int height, double fps) {
    out_.open(path, std::ios::binary);
    if (!out_) return core::make_error("{}: cannot write", path.string());
    out_ << "YUV4MPEG2 W" << width << " H" << height << " F" << std::lround(fps * 1000) << ":1000 Ip A1:1 C444\n";
    return core::ok_status();
  }
  void frame(const core::ImageRGB8& image) {
    const size_t n = static_cast<size_t>(image.width) * static_cast<size_t>(image.height);
    std::vector<uint8_t> planes(3 * n);
    for (size_t i = 0; i < n; ++i) {
      const double r = image.pixels[3 * i], g = image.pixels[3 * i + 1], b = image.pixels[3 * i + 2];
      planes[i] = static_cast<uint8_t>(std::lround(16 + (65.481 * r + 128.553 * g + 24.966 * b) / 255.0));
      planes[n + i] = static_cast<uint8_t>(std::lround(128 + (-37.797 * r - 74.203 * g + 112.0 * b) / 255.0));
      planes[2 * n + i] = static_cast<uint8_t>(std::lround(128 + (112.0 * r - 93.786 * g - 18.214 * b) / 255.0));
    }
    out_ << "FRAME\n";
    out_.write(reinterpret_cast<const char*>(planes.data()), static_cast<std::streamsize>(planes.size()));
  }

 private:
  std::ofstream out_;
};

struct Stream {
  std::shared_ptr<const core::Model> model;
  core::PoseParams pose{};
  bool has_pose = false;
  uint64_t last_sequence = 0;
  std::string name;
  std::unique_ptr<core::Decoder> decoder;  // CPU decoding, without a Vulkan device
  protocol::PoseStreamDecoder coding;      // the stream's references for delta frames
};

// The streams of a room and their rendering: on the GPU every avatar decoded into one cloud and
// sorted together (vk::Renderer::render_room, as the page does), else decoded on the CPU and
// rasterized as one scene; each render is the next PNG of a sequence or frame of a .y4m.
class RoomView {
 public:
  RoomView(vk::Renderer* vk_renderer, vk::RenderOptions vk_options, core::ThreadPool& pool, int width, int height, double azimuth,
           fs::path output)
      : vk_(vk_renderer), vk_options_(vk_options), pool_(pool), rasterizer_(&pool), width_(width), height_(height), azimuth_(azimuth),
        out_(std::move(output)), video_(out_.extension() == ".y4m") {}

  core::Status open(double fps) {
    if (out_.empty()) return core::ok_status();
    if (out_.has_parent_path()) fs::create_directories(out_.parent_path());
    return video_ ? y4m_.open(out_, width_, height_, fps) : core::ok_status();
  }

  std::map<uint32_t, Stream>& streams() { return streams_; }
  /// A stream (new, or one that came back with another avatar) to be drawn with `model` (null:
  /// not yet; its poses are decoded meanwhile).
  void set_stream(uint32_t stream_id, std::shared_ptr<const core::Model> model, std::string name) {
    auto& s = streams_[stream_id];
    s.model = std::move(model);
    s.decoder.reset();
    s.name = std::move(name);
  }
  uint64_t rendered() const { return rendered_; }

  core::Status render() {
    std::vector<std::pair<uint32_t, Stream*>> active;
    for (auto& [id, s] : streams_) {
      if (s.has_pose && s.model) active.emplace_back(id, &s);
    }
    if (active.empty()) return core::ok_status();
    std::array<double, 3> target{0, 0.9, 0};
    double spread = 0;
    for (auto& [id, s] : active) target[0] += s->pose[0] / static_cast<double>(active.size()), target[2] += s->pose[2] / static_cast<double>(active.size());
    for (auto& [id, s] : active) spread = std::max(spread, std::hypot(s->pose[0] - target[0], s->pose[2] - target[2]));
    const auto camera = core::Camera::orbit(target, azimuth_, 5, 3.2 + 2.0 * spread, width_, height_, 40);
    core::ImageRGB8 image;
    if (vk_) {
      // The room on the GPU, the way the page renders it: each avatar decoded into its slice of
      // one cloud, sorted together; models are uploaded when an avatar first appears.
      std::vector<vk::RoomAvatar> room;
      for (auto& [id, s] : active) room.push_back({id, s->model.get(), s->pose});
      auto img = vk_->render_room(room, camera, vk_options_);
      if (!img) return img.error();
      image = std::move(*img);
    } else {
      // The CPU reference: decode each avatar, rasterize them as one scene.
      core::GaussianCloud scene, cloud;
      for (auto& [id, s] : active) {
        if (!s->decoder) s->decoder = std::make_unique<core::Decoder>(*s->model, &pool_);
        s->decoder->decode(s->pose, cloud);
        scene.append(cloud);
      }
      core::ImageF f;
      rasterizer_.render(scene, camera, {}, f);
      image = core::to_rgb8(f);
    }
    if (video_) {
      y4m_.frame(image);
    } else {
      const fs::path path = out_.parent_path() / fmt::format("{}_{:04d}{}", out_.stem().string(), rendered_,
                                                             out_.has_extension() ? out_.extension().string() : ".png");
      if (auto st = core::write_png(path, image); !st) return st;
    }
    ++rendered_;
    return core::ok_status();
  }

 private:
  vk::Renderer* vk_;
  vk::RenderOptions vk_options_;
  core::ThreadPool& pool_;
  core::Rasterizer rasterizer_;
  int width_, height_;
  double azimuth_;
  fs::path out_;
  bool video_;
  Y4mWriter y4m_;
  std::map<uint32_t, Stream> streams_;
  uint64_t rendered_ = 0;
};

// Every .sca under `dir` by content id.
core::Result<std::map<std::string, std::shared_ptr<const core::Model>>> models_in(const fs::path& dir) {
  std::map<std::string, std::shared_ptr<const core::Model>> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() != ".sca") continue;
    auto m = core::ModelReader::open(e.path());
    if (!m) {
      spdlog::warn("{}: {} (skipped)", e.path().string(), m.message());
      continue;
    }
    auto model = std::make_shared<const core::Model>(std::move(*m));
    out[model->content_id()] = model;
  }
  if (ec) return core::make_error("--avatars {}: {}", dir.string(), ec.message());
  return out;
}

// Offline: the recording's streams through a RoomView, sampled at `fps` over its time line.
int render_recording(const fs::path& path, RoomView& view, const fs::path& avatars_dir, const std::optional<net::Endpoint>& http,
                     const std::string& token, const fs::path& cache, double fps, uint64_t max_frames) {
  auto reader = protocol::RecordingReader::open(path);
  if (!reader) {
    spdlog::error("{}", reader.message());
    return 1;
  }
  std::map<std::string, std::shared_ptr<const core::Model>> models;
  if (!avatars_dir.empty()) {
    auto found = models_in(avatars_dir);
    if (!found) {
      spdlog::error("{}", found.message());
      return 1;
    }
    models = std::move(*found);
  }
  auto& streams = view.streams();
  auto add = [&](const proto::Participant& p) -> core::Status {
    if (p.stream_id() == 0) return core::ok_status();
    const std::string& id = p.avatar().content_id();
    if (!models.count(id)) {
      if (!http) return core::make_error("avatar {} of '{}' is not in --avatars {} (or give --http to fetch it)", id.substr(0, 12),
                                         p.display_name(), avatars_dir.string());
      auto m = net::fetch_model(id, *http, token, cache);
      if (!m) return m.error();
      models[id] = m->model;
    }
    view.set_stream(p.stream_id(), models[id], p.display_name());
    return core::ok_status();
  };
  const double step_us = 1e6 / fps;
  std::optional<int64_t> first_frame_us;
  uint64_t frames = 0;
  int64_t next_render_us = 0;
  proto::Participant participant;
  proto::ParticipantLeft left;
  proto::PoseFrame frame;
  auto render_until = [&](int64_t t) -> core::Status {
    while (first_frame_us && next_render_us <= t && (max_frames == 0 || view.rendered() < max_frames)) {
      if (auto st = view.render(); !st) return st;
      next_render_us += static_cast<int64_t>(step_us);
    }
    return core::ok_status();
  };
  while (auto r = (*reader)->next()) {
    if (auto st = render_until(r->time_us - 1); !st) {
      spdlog::error("render: {}", st.message());
      return 1;
    }
    if (max_frames != 0 && view.rendered() >= max_frames) break;
    if ((r->type == protocol::RecordType::kPresent || r->type == protocol::RecordType::kJoined) && participant.ParseFromString(r->payload)) {
      if (auto st = add(participant); !st) {
        spdlog::error("{}", st.message());
        return 1;
      }
    } else if (r->type == protocol::RecordType::kLeft && left.ParseFromString(r->payload)) {
      streams.erase(left.stream_id());
    } else if (r->type == protocol::RecordType::kFrame && frame.ParseFromString(r->payload)) {
      auto it = streams.find(frame.stream_id());
      if (it == streams.end()) continue;
      if (it->second.coding.decode(frame, it->second.pose) != protocol::PoseDecode::kDecoded) continue;
      it->second.has_pose = true;
      ++frames;
      if (!first_frame_us) {
        first_frame_us = r->time_us;
        next_render_us = r->time_us;
      }
    }
  }
  if (auto st = render_until(next_render_us); !st) {  // the last instant
    spdlog::error("render: {}", st.message());
    return 1;
  }
  if (!(*reader)->stopped().empty()) spdlog::warn("{}: {} (rendered up to there)", path.string(), (*reader)->stopped());
  fmt::print("splatcast-client: {} recorded frames of {} streams, {} images at {} fps\n", frames, streams.size(), view.rendered(), fps);
  return view.rendered() > 0 ? 0 : 1;
}

}  // namespace

int run(int argc, char** argv) {
  cli::Command flags(kHelp);
  std::string server_url, http_url, room, token, output, backend = "auto", raster_name = "quads", recording, avatars_dir;
  std::string cache_flag = net::default_model_cache().string();
  std::string pose_coding = "delta";
  bool whole_models = false;
  int max_frames = 30, every = 1, width = 512, height = 512;
  double duration = 60, azimuth = 0, fps = 30;
  flags.text("--server", server_url);
  flags.text("--http", http_url);
  flags.text("--room", room);
  flags.text("--token", token);
  flags.text("--cache", cache_flag);
  flags.number("--frames", max_frames, 0, 1e7);
  flags.number("--duration", duration, 0.1, 1e7);
  flags.number("--every", every, 1, 1e6);
  flags.text("-o,--output", output);
  flags.toggle("--whole-models", whole_models);
  flags.text("--backend", backend);
  flags.text("--raster", raster_name);
  flags.number("--width", width, 16, 8192);
  flags.number("--height", height, 16, 8192);
  flags.number("--azimuth", azimuth, -3600, 3600);
  flags.text("--recording", recording);
  flags.text("--avatars", avatars_dir);
  flags.number("--fps", fps, 0.1, 1000);
  flags.text("--pose-coding", pose_coding);
  if (!flags.parse(argc, argv)) return 0;
  const fs::path cache = cache_flag;
  if (!recording.empty()) {
    if (output.empty()) throw UsageError{"--recording needs -o OUT (PNGs, or a .y4m video)"};
    if (avatars_dir.empty() && http_url.empty()) throw UsageError{"--recording needs --avatars DIR or --http URL for the models"};
  } else {
    if (server_url.empty() || room.empty()) throw UsageError{"--server and --room are required"};
    if (!avatars_dir.empty() || flags.given("fps")) throw UsageError{"--avatars and --fps apply to --recording"};
  }
  if (pose_coding != "delta" && pose_coding != "f16") throw UsageError{"--pose-coding: delta or f16"};
  if (backend != "auto" && backend != "vulkan" && backend != "cpu") throw UsageError{"--backend: auto, vulkan or cpu"};
  const auto raster_path = vk::parse_raster_path(raster_name);
  if (!raster_path) throw UsageError{"--raster: " + raster_path.message()};
  vk::RenderOptions vk_options;
  vk_options.raster = *raster_path;
  if (token.empty()) token = cli::env("SPLATCAST_TOKEN");
  const std::vector<std::string> servers = cli::split_list(server_url);
  for (const auto& url : servers) {
    if (auto e = net::parse_url(url); !e) throw UsageError{"--server: " + e.message()};
  }
  net::Endpoint http;
  if (!http_url.empty()) {
    auto h = net::parse_url(http_url);
    if (!h) throw UsageError{"--http: " + h.message()};
    http = *h;
  } else if (recording.empty()) {
    if (servers.empty()) throw UsageError{"--server is required"};
    http = *net::parse_url(servers.front());
    if (http.scheme == "grpc") throw UsageError{"--http http://host:port is needed with a grpc:// server (models come over HTTP)"};
  }

  // The renderer: Vulkan when asked or available, else the CPU reference.
  std::unique_ptr<vk::Context> vk_context;
  std::unique_ptr<vk::Renderer> vk_renderer;
  // With auto, only "no device" (kUnavailable) falls back to the CPU: a device that runs out of
  // memory or refuses a shader is an error to report, not a reason to render 50x slower.
  if (backend != "cpu" && !output.empty()) {
    auto ctx = vk::Context::create({});
    core::Result<std::unique_ptr<vk::Renderer>> r = core::make_error(core::ErrorCode::kUnavailable, "no Vulkan context");
    if (ctx) r = vk::Renderer::create(**ctx);
    const core::Error* failure = !ctx ? &ctx.error() : !r ? &r.error() : nullptr;
    if (!failure) {
      vk_context = std::move(*ctx);
      vk_renderer = std::move(*r);
      spdlog::info("rendering with Vulkan on {} ({} path)", vk_context->device_name(), vk::raster_path_name(*raster_path));
    } else if (backend == "vulkan" || failure->code != core::ErrorCode::kUnavailable) {
      spdlog::error("{} ({})", failure->message, core::error_code_name(failure->code));
      return 1;
    } else {
      spdlog::info("no Vulkan device ({}): rendering with the CPU reference", failure->message);
    }
  }
  core::ThreadPool pool(0);
  if (!recording.empty()) {
    std::optional<net::Endpoint> http_endpoint;
    if (!http_url.empty()) http_endpoint = http;
    RoomView view(vk_renderer.get(), vk_options, pool, width, height, azimuth, output);
    if (auto st = view.open(fps); !st) {
      spdlog::error("{}", st.message());
      return 1;
    }
    return render_recording(recording, view, avatars_dir, http_endpoint, token, cache, fps, flags.given("frames") ? static_cast<uint64_t>(max_frames) : 0);
  }

  net::SessionOptions options;
  options.token = token;
  options.room = room;
  const auto start = std::chrono::steady_clock::now();
  const auto give_up_at = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(duration));
  size_t server_index = 0;
  proto::ClientMessage join;
  join.mutable_join()->set_room(room);
  join.mutable_join()->set_identity("splatcast-client");
  join.mutable_join()->set_pose_coding(pose_coding == "delta" ? proto::POSE_CODING_DELTA : proto::POSE_CODING_F16);
  // Connects (again) and joins; models stay cached, so a move to another node downloads nothing.
  auto connect = [&]() -> core::Result<std::unique_ptr<net::SessionClient>> {
    auto s = net::connect_with_backoff(servers, options, server_index, give_up_at);
    if (!s) return s.error();
    if (auto st = (*s)->send(join); !st) return st.error();
    spdlog::info("connected to {}", servers[server_index]);
    if (http_url.empty() && servers.size() > 1) {
      if (auto e = net::parse_url(servers[server_index]); e && e->scheme == "ws") http = *e;
    }
    return s;
  };
  auto connected = connect();
  if (!connected) {
    spdlog::error("{}", connected.message());
    return 1;
  }
  std::unique_ptr<net::SessionClient> session = std::move(*connected);
  int reconnects = 0;
  uint64_t bytes_before_reconnects = 0;

  RoomView view(vk_renderer.get(), vk_options, pool, width, height, azimuth, output);
  if (auto st = view.open(30); !st) {
    spdlog::error("{}", st.message());
    return 1;
  }
  auto& streams = view.streams();

  // Models by content id: verified ones, and those still downloading in the background (whose
  // previews the streams are drawn with meanwhile).
  std::map<std::string, std::shared_ptr<const core::Model>> models;
  std::map<std::string, std::unique_ptr<net::ModelDownload>> downloads;
  std::map<uint32_t, std::pair<std::string, std::string>> stream_avatars;  // stream id -> content id, display name
  uint64_t downloaded = 0;
  auto add_participant = [&](const proto::Participant& p) -> core::Status {
    if (p.stream_id() == 0) return core::ok_status();
    const std::string& id = p.avatar().content_id();
    stream_avatars[p.stream_id()] = {id, p.display_name()};
    spdlog::info("participant {} '{}' streams avatar {}", p.participant_id(), p.display_name(), id.substr(0, 12));
    // The stream decodes its poses from now on (a delta needs the frames before it); it is drawn
    // once its model, or a preview of it, is there.
    view.set_stream(p.stream_id(), models.count(id) ? models[id] : nullptr, p.display_name());
    if (!models.count(id) && !downloads.count(id)) {
      downloads[id] = std::make_unique<net::ModelDownload>(id, http, token, cache, !whole_models);
    }
    return core::ok_status();
  };
  // What the downloads brought since the last look: a preview or the verified model, drawn from
  // now on by every stream of that avatar.
  auto poll_downloads = [&]() -> core::Status {
    for (auto it = downloads.begin(); it != downloads.end();) {
      const std::string id = it->first;
      net::ModelDownload& d = *it->second;
      const auto update = d.take();
      if (update) {
        if (update->final) {
          const net::FetchedModel& m = update->fetched;
          if (m.cache_was_damaged) spdlog::warn("model {}: cached copy is stale or damaged; fetching again", id.substr(0, 12));
          if (m.from_cache) {
            spdlog::info("model {}: from the cache ({})", id.substr(0, 12), cache.string());
          } else {
            spdlog::info("model {}: downloaded {:.2f} MB in {:.2f} s, verified, cached", id.substr(0, 12), static_cast<double>(m.downloaded_bytes) / 1e6,
                         m.seconds);
          }
          downloaded += m.downloaded_bytes;
          models[id] = update->model;
        } else {
          spdlog::info("model {}: preview of {} of {} levels ({} of {} Gaussians) after {:.2f} s", id.substr(0, 12), update->levels_present,
                       update->levels, update->gaussians_present, update->model->counts().num_gaussians, update->seconds);
        }
        for (const auto& [stream, avatar] : stream_avatars) {
          if (avatar.first == id) view.set_stream(stream, update->model, avatar.second);
        }
      }
      if (d.finished()) {
        if (auto failure = d.failure()) return *failure;
        it = downloads.erase(it);
      } else {
        ++it;
      }
    }
    return core::ok_status();
  };

  std::vector<double> capture_latency_ms, server_latency_ms;
  double clock_offset_us = 0;  // server clock - this clock
  double best_rtt_us = 1e18;
  uint64_t frames = 0, gaps = 0, unusable = 0;
  auto last_ping = start - std::chrono::seconds(10);
  bool welcomed = false, render_pending = false;
  int exit_code = 0;

  while (std::chrono::steady_clock::now() - start < std::chrono::duration<double>(duration)) {
    if (max_frames > 0 && !output.empty() && view.rendered() >= static_cast<uint64_t>(max_frames)) break;
    const auto now = std::chrono::steady_clock::now();
    if (welcomed && now - last_ping > std::chrono::seconds(1)) {
      last_ping = now;
      proto::ClientMessage ping;
      ping.mutable_ping()->set_client_time_us(protocol::unix_time_us());
      (void)session->send(ping);
    }
    if (auto st = poll_downloads(); !st) {
      spdlog::error("{}", st.message());
      exit_code = 1;
      break;
    }
    // Everything that has arrived is taken first; a render shows only the newest poses, so a
    // slow renderer skips frames instead of falling behind the stream.
    int64_t arrival_us = 0;
    auto m = session->receive(std::chrono::milliseconds(0), &arrival_us);
    if (!m && render_pending) {
      render_pending = false;
      if (auto st = view.render(); !st) {
        spdlog::error("render: {}", st.message());
        return 1;
      }
      continue;
    }
    if (!m) m = session->receive(std::chrono::milliseconds(200), &arrival_us);
    if (!m) {
      if (session->closed()) {
        // Lost: move to the next node and join again; the Welcome brings the room back.
        spdlog::warn("connection to {} lost: {}", servers[server_index], session->close_reason());
        bytes_before_reconnects += session->bytes_received();
        server_index = (server_index + 1) % servers.size();
        auto again = connect();
        if (!again) {
          spdlog::error("{}", again.message());
          exit_code = 1;
          break;
        }
        session = std::move(*again);
        streams.clear();
        stream_avatars.clear();
        welcomed = false;
        ++reconnects;
      }
      continue;
    }
    if (m->has_error()) {
      spdlog::error("server: {}", m->error().message());
      if (!welcomed) {
        exit_code = 1;
        break;
      }
    } else if (m->has_disconnect()) {
      // A draining node or a slow-consumer cut: the connection closes next and we move on.
      spdlog::warn("disconnected by the server: {}", m->disconnect().message());
    } else if (m->has_welcome()) {
      welcomed = true;
      spdlog::info("joined room '{}' as participant {} ({} participants)", m->welcome().room(), m->welcome().participant_id(),
                   m->welcome().participants_size());
      for (const auto& p : m->welcome().participants()) {
        if (auto s = add_participant(p); !s) {
          spdlog::error("{}", s.message());
          return 1;
        }
      }
    } else if (m->has_participant_joined()) {
      if (auto s = add_participant(m->participant_joined().participant()); !s) spdlog::error("{}", s.message());
    } else if (m->has_participant_left()) {
      streams.erase(m->participant_left().stream_id());
      stream_avatars.erase(m->participant_left().stream_id());
      spdlog::info("participant {} left", m->participant_left().participant_id());
    } else if (m->has_pong()) {
      const double t1 = static_cast<double>(arrival_us);
      const double t0 = static_cast<double>(m->pong().client_time_us());
      const double rtt = t1 - t0;
      if (rtt < best_rtt_us) {  // the fastest exchange bounds the offset best
        best_rtt_us = rtt;
        clock_offset_us = static_cast<double>(m->pong().server_time_us()) - (t0 + t1) / 2;
      }
    } else if (m->has_frame()) {
      const auto& f = m->frame();
      auto it = streams.find(f.stream_id());
      if (it == streams.end()) continue;
      Stream& s = it->second;
      std::string why;
      const protocol::PoseDecode decoded = s.coding.decode(f, s.pose, &why);
      if (decoded == protocol::PoseDecode::kInvalid) {
        spdlog::warn("stream {}: {}", f.stream_id(), why);
        continue;
      }
      if (decoded == protocol::PoseDecode::kNeedsKey) {  // the server sends a key frame next
        ++unusable;
        continue;
      }
      const double now_us = static_cast<double>(arrival_us);
      const int64_t capture_us = s.coding.capture_time_us();  // a delta's is relative to its reference
      capture_latency_ms.push_back((now_us - static_cast<double>(capture_us)) / 1000.0);
      const double server_time_us = static_cast<double>(capture_us + f.server_delay_us());
      server_latency_ms.push_back((now_us + clock_offset_us - server_time_us) / 1000.0);
      if (s.last_sequence != 0 && f.sequence() > s.last_sequence + 1) gaps += f.sequence() - s.last_sequence - 1;
      s.last_sequence = std::max(s.last_sequence, f.sequence());
      s.has_pose = true;
      ++frames;
      if (!output.empty() && frames % static_cast<uint64_t>(every) == 0) render_pending = true;
    }
  }
  session->close();
  // Downloads still running are finished (a cache entry is never left half written) and said.
  for (auto& [id, d] : downloads) d->wait();
  if (auto st = poll_downloads(); !st && exit_code == 0) {
    spdlog::error("{}", st.message());
    exit_code = 1;
  }
  const uint64_t session_bytes = bytes_before_reconnects + session->bytes_received();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fmt::print("splatcast-client: {} frames in {:.1f} s ({:.1f}/s), {} rendered{}, {} sequence gaps (frames the server "
             "replaced or lost)\n",
             frames, seconds, static_cast<double>(frames) / seconds, view.rendered(),
             output.empty() ? "" : fmt::format(" to {}", output), gaps);
  if (unusable != 0) fmt::print("  {} delta frames arrived without their reference and were skipped\n", unusable);
  fmt::print("  capture->receipt latency: p50 {:.2f} ms, p99 {:.2f} ms; server->receipt (offset {:.2f} ms): p50 {:.2f} ms, p99 {:.2f} ms\n",
             cli::percentile(capture_latency_ms, 0.5), cli::percentile(capture_latency_ms, 0.99), clock_offset_us / 1000.0,
             cli::percentile(server_latency_ms, 0.5), cli::percentile(server_latency_ms, 0.99));
  fmt::print("  session bytes received {} ({:.0f} per frame, control messages included); model bytes downloaded {}; {} reconnects\n",
             session_bytes, frames ? static_cast<double>(session_bytes) / static_cast<double>(frames) : 0.0, downloaded, reconnects);
  if (exit_code == 0 && welcomed && frames == 0) spdlog::warn("no frames arrived (is anyone publishing in '{}'?)", room);
  return welcomed ? exit_code : 1;
}

int main(int argc, char** argv) {
  spdlog::set_pattern("[%H:%M:%S.%e] %v");
  return cli::run_program("splatcast-client", [&] { return run(argc, argv); });
}
