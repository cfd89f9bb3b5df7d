// The bus the room hub publishes through (DESIGN.md §7): frames and room events leave the hub here
// and come back to every node's hub that watches the room, its own included. The in-process bus
// serves one machine; a NATS bus carries rooms across nodes.
#pragma once

#include <mutex>
#include <string>
#include <string_view>

#include "splatcast/server/outbox.h"

namespace splatcast::server {

class BusSink {
 public:
  virtual ~BusSink() = default;
  virtual void on_bus_frame(const std::string& room, const SharedMessage& frame) = 0;
  virtual void on_bus_event(const std::string& room, const SharedMessage& event) = 0;
};

class Bus {
 public:
  virtual ~Bus() = default;
  virtual std::string_view name() const = 0;
  virtual void attach(BusSink* sink) = 0;
  /// Interest: this node has participants in `room` (frames for other rooms need not come here).
  virtual void watch_room(const std::string& room) = 0;
  virtual void unwatch_room(const std::string& room) = 0;
  virtual void publish_frame(const std::string& room, const SharedMessage& frame) = 0;
  virtual void publish_event(const std::string& room, const SharedMessage& event) = 0;
};

/// One node: publishing is a direct call into the attached hub, on the publisher's thread.
class InProcessBus final : public Bus {
 public:
  std::string_view name() const override { return "in-process"; }
  void attach(BusSink* sink) override { sink_ = sink; }
  void watch_room(const std::string&) override {}
  void unwatch_room(const std::string&) override {}
  void publish_frame(const std::string& room, const SharedMessage& frame) override {
    if (sink_) sink_->on_bus_frame(room, frame);
  }
  void publish_event(const std::string& room, const SharedMessage& event) override {
    if (sink_) sink_->on_bus_event(room, event);
  }

 private:
  BusSink* sink_ = nullptr;
};

}  // namespace splatcast::server
