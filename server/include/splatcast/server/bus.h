// The bus the room hub publishes through (DESIGN.md §7): frames and room events leave the hub here
// and come back to every node's hub that watches the room, its own included. The in-process bus
// serves one machine; a NATS bus carries rooms across nodes.
#pragma once

#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "splatcast/protocol/outbox.h"

namespace splatcast::server {
// The server is built on the wire protocol (splatcast::protocol): its names are used unqualified here.
using namespace ::splatcast::protocol;
}  // namespace splatcast::server

namespace splatcast::server {

/// A room as the other nodes see it: their participants (with the node each is on) and the latest
/// frame of each of their streams.
struct RemoteRoomState {
  std::vector<std::pair<proto::Participant, std::string>> participants;
  std::vector<proto::PoseFrame> latest_frames;
};

class BusSink {
 public:
  virtual ~BusSink() = default;
  virtual void on_bus_frame(const std::string& room, const SharedMessage& frame) = 0;
  /// `origin_node` is empty for events of this node.
  virtual void on_bus_event(const std::string& room, const SharedMessage& event, const std::string& origin_node) = 0;
  /// This node's part of `room` (local participants and their streams' latest frames), for a
  /// node that starts watching it.
  virtual proto::RoomSnapshot room_snapshot(const std::string& room) = 0;
  /// A node stopped answering: its participants are gone.
  virtual void on_node_lost(const std::string& node) = 0;
};

class Bus {
 public:
  virtual ~Bus() = default;
  virtual std::string_view name() const = 0;
  virtual void attach(BusSink* sink) = 0;
  /// Interest: this node has participants in `room`. `synced` is called once with what the other
  /// nodes hold of it — at once (one node), or later from the bus's own thread (NATS waits for the
  /// other nodes' answers) — and never while the caller can hold a hub lock: the hub calls this
  /// with no lock held, and nothing here waits on an I/O thread.
  using RoomSynced = std::function<void(RemoteRoomState)>;
  virtual void watch_room(const std::string& room, RoomSynced synced) = 0;
  virtual void unwatch_room(const std::string& room) = 0;
  /// Interest in the room's frames: this node has viewers in it.
  virtual void watch_frames(const std::string& room, bool watch) = 0;
  /// Deliver to this node's hub and to every other node watching the room.
  virtual void publish_frame(const std::string& room, const SharedMessage& frame) = 0;
  virtual void publish_event(const std::string& room, const SharedMessage& event) = 0;
  /// Stops delivering to the hub (before the hub goes); what was published is flushed.
  virtual void close() {}
};

/// One node: publishing is a direct call into the attached hub, on the publisher's thread.
class InProcessBus final : public Bus {
 public:
  std::string_view name() const override { return "in-process"; }
  void attach(BusSink* sink) override { sink_ = sink; }
  void watch_room(const std::string&, RoomSynced synced) override { synced({}); }
  void unwatch_room(const std::string&) override {}
  void watch_frames(const std::string&, bool) override {}
  void publish_frame(const std::string& room, const SharedMessage& frame) override {
    if (sink_) sink_->on_bus_frame(room, frame);
  }
  void publish_event(const std::string& room, const SharedMessage& event) override {
    if (sink_) sink_->on_bus_event(room, event, {});
  }

 private:
  BusSink* sink_ = nullptr;
};

}  // namespace splatcast::server
