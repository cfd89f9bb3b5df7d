// A participant inside the server that plays a pose sequence into a room, looping: the demo room
// of `make run` (and of `splatcast-server --demo-room`). It goes through the hub like any
// publisher, so viewers see an ordinary participant.
#pragma once

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "splatcast/core/motion.h"
#include "splatcast/server/hub.h"

namespace splatcast::server {

class LocalConnection;

/// A motion made ready to stand beside others in a demo room: turned about the vertical so that
/// its mean heading (the pelvis' forward direction, averaged over the frames) faces +Z, the
/// clients' front, and moved so that its mean root position on the floor is (x, 0).
core::PoseSequence place_demo_motion(core::PoseSequence motion, float x);

class DemoPublisher {
 public:
  /// `identity` names the participant (one per demo avatar in a room).
  DemoPublisher(Hub& hub, std::string room, std::string avatar_id, core::PoseSequence motion, double rate_hz, std::string identity = "demo");
  ~DemoPublisher();
  DemoPublisher(const DemoPublisher&) = delete;
  DemoPublisher& operator=(const DemoPublisher&) = delete;

  /// Joins and starts the playback thread; the error is the hub's refusal of the join.
  core::Status start();
  void stop();

 private:
  void run();

  Hub& hub_;
  std::string room_, avatar_id_, identity_;
  core::PoseSequence motion_;
  double rate_hz_;
  std::shared_ptr<LocalConnection> sink_;
  std::thread thread_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
};

}  // namespace splatcast::server
