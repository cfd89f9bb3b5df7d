// The hub's bus across server nodes, on NATS (Debian's cnats client and nats-server).
//
// Subjects, per room: `splatcast.room.<room>.frames` (each frame's ServerMessage bytes, as fanned
// out — core NATS, at most once, which suits latest-wins), `splatcast.room.<room>.events`
// (BusEvent: participant joined/left with the node it happened on) and
// `splatcast.room.<room>.sync` (request/reply: a node that starts watching a room asks the others
// for their RoomSnapshot, so a late joiner anywhere gets the room's state and latest frames).
// Nodes heartbeat on `splatcast.nodes.heartbeat`; a node unheard for `node_timeout` is lost and
// its participants leave everywhere. A node subscribes to a room's events while it has
// participants there and to its frames only while it has viewers there; the connection is made
// with no-echo, so nothing a node publishes comes back to it.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "splatcast/core/result.h"
#include "splatcast/server/bus.h"
#include "splatcast/server/metrics.h"

namespace splatcast::server {

struct NatsOptions {
  std::string url = "nats://127.0.0.1:4222";
  std::string node_id;  // empty: host name, pid and a random suffix
  std::chrono::milliseconds heartbeat{500};
  std::chrono::milliseconds node_timeout{2000};
  std::chrono::milliseconds sync_timeout{150};
};

class NatsBus final : public Bus {
 public:
  static core::Result<std::unique_ptr<NatsBus>> connect(NatsOptions options, Metrics& metrics);
  ~NatsBus() override;

  std::string_view name() const override { return "nats"; }
  const std::string& node_id() const { return options_.node_id; }
  void attach(BusSink* sink) override;
  void watch_room(const std::string& room, RoomSynced synced) override;
  void unwatch_room(const std::string& room) override;
  void watch_frames(const std::string& room, bool watch) override;
  void publish_frame(const std::string& room, const SharedMessage& frame) override;
  void publish_event(const std::string& room, const SharedMessage& event) override;
  void close() override;

  struct Impl;

 private:
  NatsBus(NatsOptions options, Metrics& metrics);
  void run_heartbeat();
  void run_syncs();  // hands each room sync's answers to the hub at its deadline

  NatsOptions options_;
  Metrics& metrics_;
  std::unique_ptr<Impl> impl_;
  std::atomic<BusSink*> sink_{nullptr};
  std::thread heartbeat_;
  std::thread syncs_;
  std::mutex stop_mu_;
  std::condition_variable stop_cv_;
  bool stop_ = false;
};

}  // namespace splatcast::server
