// The room hub: participants, streams and fan-out (DESIGN.md §7), independent of the transport.
//
// Transports (WebSocket, gRPC, the in-process demo publisher) derive from Connection, hand every
// received message to Hub::on_bytes / on_message, and write what Connection::outbox() yields,
// calling written() after each write. Frames are encoded once and the same buffer goes to every
// subscriber; each subscriber keeps at most one unsent frame per stream (latest-wins, the replaced
// one counted as dropped); control messages are reliable up to a byte bound; a connection whose
// write has been stuck past `slow_timeout`, or whose control queue passes its bound, is
// disconnected with a reason while the others go on.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "splatcast/server/avatar_store.h"
#include "splatcast/server/bus.h"
#include "splatcast/server/metrics.h"
#include "splatcast/server/outbox.h"
#include "splatcast/server/protocol.h"
#include "splatcast/server/token.h"

namespace splatcast::server {

struct HubLimits {
  size_t max_message_bytes = 4096;          // one ClientMessage
  double max_messages_per_second = 240;     // per connection, token bucket
  double burst_messages = 480;
  size_t max_control_bytes = 1 << 20;       // reliable messages queued per connection
  std::chrono::milliseconds slow_timeout{2000};
  size_t max_participants_per_room = 4096;
  std::vector<std::string> rooms;           // when non-empty, the only rooms that exist
  uint32_t first_participant_id = 1;        // several nodes: each starts elsewhere (see decisions)
};

class Hub;

class Connection : public std::enable_shared_from_this<Connection> {
 public:
  /// `claims` is empty in the open (tokenless, loopback-only) mode.
  Connection(std::string transport, std::string peer, std::optional<TokenClaims> claims, const HubLimits& limits);
  virtual ~Connection() = default;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  Outbox& outbox() { return outbox_; }
  const std::string& transport() const { return transport_; }
  const std::string& peer() const { return peer_; }
  uint64_t id() const { return id_; }

  /// The outbox has something to write. Thread-safe; must not call into the hub synchronously.
  virtual void wake() = 0;
  /// Close now without draining the outbox (a peer that does not read). Thread-safe.
  virtual void abort() = 0;

  /// After each completed write: progress for stall detection, counters, latency.
  void written(const Encoded& message, Metrics& metrics);

 private:
  friend class Hub;
  const std::string transport_;
  const std::string peer_;
  const std::optional<TokenClaims> claims_;
  const uint64_t id_;
  Outbox outbox_;

  // Hub state, guarded by mu_.
  std::mutex mu_;
  bool joined_ = false;
  bool closed_ = false;
  std::string room_;
  uint32_t participant_id_ = 0;
  uint32_t stream_id_ = 0;
  uint64_t last_sequence_ = 0;
  double tokens_;
  Clock::time_point refill_at_;
  Clock::time_point last_rate_error_{};
  uint64_t rate_limited_ = 0;
};

class Hub final : public BusSink {
 public:
  Hub(const AvatarStore& avatars, Bus& bus, Metrics& metrics, HubLimits limits);
  ~Hub() override;
  Hub(const Hub&) = delete;
  Hub& operator=(const Hub&) = delete;

  void on_open(const std::shared_ptr<Connection>& connection);
  /// Untrusted bytes of one message (a WebSocket frame): size cap, parse, checks, dispatch.
  void on_bytes(const std::shared_ptr<Connection>& connection, std::span<const std::byte> bytes);
  /// A message already parsed by the transport (gRPC); `wire_bytes` is its encoded size.
  void on_message(const std::shared_ptr<Connection>& connection, const proto::ClientMessage& message, size_t wire_bytes);
  /// The transport is gone: leave the room (others are told), forget the connection.
  void on_close(const std::shared_ptr<Connection>& connection, std::string_view why);

  /// Sends every connection a Disconnect(SHUTTING_DOWN); transports close after writing it.
  void shutdown(std::string_view message);
  /// Disconnects connections whose write has been stuck past the slow timeout. Call periodically.
  void sweep();

  size_t connection_count() const;
  int64_t room_count() const;
  int64_t participant_count() const;
  const HubLimits& limits() const { return limits_; }
  const AvatarStore& avatars() const { return avatars_; }
  Metrics& metrics() { return metrics_; }

  void on_bus_frame(const std::string& room, const SharedMessage& frame) override;
  void on_bus_event(const std::string& room, const SharedMessage& event, const std::string& origin_node) override;
  proto::RoomSnapshot room_snapshot(const std::string& room) override;
  void on_node_lost(const std::string& node) override;

 private:
  struct Member {
    std::shared_ptr<Connection> connection;
    proto::Participant info;
    bool subscribe = true;
  };
  struct RemoteMember {
    proto::Participant info;
    std::string node;
  };
  struct Room {
    std::mutex mu;
    std::map<uint32_t, Member> members;            // by participant id: this node's
    std::map<uint32_t, RemoteMember> remote;       // by participant id: on other nodes
    std::map<uint32_t, SharedMessage> latest;      // by stream id: the last frame
    size_t viewers = 0;                            // members that subscribe
  };

  void handle_join(const std::shared_ptr<Connection>& c, const proto::Join& join);
  void handle_frame(const std::shared_ptr<Connection>& c, const proto::PoseFrame& frame);
  void handle_ping(const std::shared_ptr<Connection>& c, const proto::Ping& ping);
  void leave(const std::shared_ptr<Connection>& c, std::string_view reason);
  void drop_room_if_empty(const std::string& room_name);
  void refuse(const std::shared_ptr<Connection>& c, const Refusal& refusal);
  void send_control(const std::shared_ptr<Connection>& c, SharedMessage message);
  void disconnect(const std::shared_ptr<Connection>& c, proto::DisconnectReason reason, const std::string& message,
                  bool abort_now);
  void disconnect_stalled(const std::shared_ptr<Connection>& c);
  bool take_token(Connection& c);
  std::shared_ptr<Room> find_room(const std::string& name) const;

  const AvatarStore& avatars_;
  Bus& bus_;
  Metrics& metrics_;
  const HubLimits limits_;
  std::atomic<uint32_t> next_participant_;

  mutable std::mutex rooms_mu_;
  std::map<std::string, std::shared_ptr<Room>> rooms_;
  mutable std::mutex connections_mu_;
  std::map<uint64_t, std::weak_ptr<Connection>> connections_;
  std::atomic<bool> shutting_down_{false};
};

}  // namespace splatcast::server
