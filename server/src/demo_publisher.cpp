// The in-server demo publisher.
#include "splatcast/server/demo_publisher.h"

#include "splatcast/server/local_connection.h"

#include "splatcast/core/skeleton.h"

#include <spdlog/spdlog.h>

#include <cmath>

namespace splatcast::server {

core::PoseSequence place_demo_motion(core::PoseSequence motion, float x) {
  if (motion.frames.empty()) return motion;
  double hx = 0, hz = 0, mx = 0, mz = 0;
  for (const auto& f : motion.frames) {
    const core::Mat3d r = core::rodrigues(core::Vec3d(f[3], f[4], f[5]));
    hx += r(0, 2);  // the pelvis' forward axis (+Z at rest) in the world
    hz += r(2, 2);
    mx += f[0];
    mz += f[2];
  }
  const double n = static_cast<double>(motion.frames.size());
  mx /= n;
  mz /= n;
  const double heading = (std::abs(hx) + std::abs(hz) > 1e-9) ? std::atan2(hx, hz) : 0.0;
  const core::Mat3d turn = core::rodrigues(core::Vec3d(0, -heading, 0));
  for (auto& f : motion.frames) {
    const core::Vec3d w = core::axis_angle_from_matrix(turn * core::rodrigues(core::Vec3d(f[3], f[4], f[5])));
    const core::Vec3d t = turn * core::Vec3d(f[0] - mx, 0, f[2] - mz);
    f[0] = static_cast<float>(t.x()) + x;
    f[2] = static_cast<float>(t.z());
    for (int k = 0; k < 3; ++k) f[3 + static_cast<size_t>(k)] = static_cast<float>(w[k]);
  }
  return motion;
}

DemoPublisher::DemoPublisher(Hub& hub, std::string room, std::string avatar_id, core::PoseSequence motion, double rate_hz, std::string identity)
    : hub_(hub), room_(std::move(room)), avatar_id_(std::move(avatar_id)), identity_(std::move(identity)), motion_(std::move(motion)), rate_hz_(rate_hz) {}

DemoPublisher::~DemoPublisher() { stop(); }

core::Status DemoPublisher::start() {
  if (motion_.frames.empty()) return core::make_error("demo publisher: the motion has no frames");
  sink_ = std::make_shared<LocalConnection>("internal", "demo-publisher", std::nullopt, hub_.limits(), hub_.metrics());
  hub_.on_open(sink_);
  proto::ClientMessage join;
  join.mutable_join()->set_room(room_);
  join.mutable_join()->set_identity(identity_);
  join.mutable_join()->set_display_name("demo avatar (" + motion_.source + ")");
  join.mutable_join()->set_avatar_id(avatar_id_);
  join.mutable_join()->set_no_subscribe(true);
  hub_.on_message(sink_, join, 0);
  if (!sink_->wait_for_welcome(std::chrono::seconds(10))) return core::make_error("demo publisher: join refused: {}", sink_->last_error());
  thread_ = std::thread([this] { run(); });
  return core::ok_status();
}

void DemoPublisher::stop() {
  {
    std::lock_guard lock(mu_);
    if (stop_) return;
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (sink_) hub_.on_close(sink_, "demo stopped");
}

void DemoPublisher::run() {
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz_));
  const auto start = Clock::now();
  uint64_t sequence = 0;
  for (;;) {
    const auto due = start + period * static_cast<int64_t>(sequence);
    {
      std::unique_lock lock(mu_);
      if (cv_.wait_until(lock, due, [&] { return stop_; })) return;
    }
    // Motion time follows the wall clock, so the playback speed does not depend on the rate.
    const double t = static_cast<double>(sequence) / rate_hz_;
    const size_t n = motion_.frames.size();
    const double f = std::fmod(t * motion_.fps, static_cast<double>(n));
    const size_t i0 = static_cast<size_t>(f) % n;
    proto::ClientMessage m;
    encode_pose(motion_.frames[i0], *m.mutable_frame());
    m.mutable_frame()->set_sequence(++sequence);
    m.mutable_frame()->set_capture_time_us(unix_time_us());
    hub_.on_message(sink_, m, 0);
  }
}

}  // namespace splatcast::server
