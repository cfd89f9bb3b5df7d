// Rooms, participants and fan-out.
#include "splatcast/server/hub.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <ctime>
#include <random>

namespace splatcast::server {
namespace {

std::atomic<uint64_t> g_next_connection{1};

SharedMessage error_message(const Refusal& refusal) {
  proto::ServerMessage m;
  m.mutable_error()->set_code(refusal.code);
  m.mutable_error()->set_message(refusal.message);
  return encode(std::move(m));
}

}  // namespace

void WakeGroup::add(const std::shared_ptr<Connection>& c) {
  bool first = false;
  {
    std::lock_guard lock(mu_);
    pending_.push_back(Queued{c, c->hot()});
    first = !scheduled_;
    scheduled_ = true;
  }
  if (first) schedule();
}

void WakeGroup::run() {
  {
    std::lock_guard lock(mu_);
    running_.swap(pending_);
    scheduled_ = false;
  }
  const size_t n = running_.size();
  for (size_t i = 0; i < n && i < kPrefetchAhead; ++i) prefetch_hot(running_[i].hot);
  for (size_t i = 0; i < n; ++i) {
    if (i + kPrefetchAhead < n) prefetch_hot(running_[i + kPrefetchAhead].hot);
    if (auto c = running_[i].connection.lock()) c->wake_here();
  }
  running_.clear();  // the capacity stays for the next run
}

Connection::Connection(std::string transport, std::string peer, std::optional<TokenClaims> claims, const HubLimits& limits)
    : transport_(std::move(transport)),
      peer_(std::move(peer)),
      claims_(std::move(claims)),
      id_(g_next_connection.fetch_add(1)),
      outbox_(limits.max_control_bytes),
      tokens_(limits.burst_messages),
      refill_at_(Clock::now()) {
  // The allocation's head (make_shared's counts, which a weak_ptr's lock takes, and the vtable
  // pointer), and the outbox through the read probe.
  const auto head = reinterpret_cast<uintptr_t>(this) - 16;
  const auto from = reinterpret_cast<uintptr_t>(&outbox_);
  const auto to = reinterpret_cast<uintptr_t>(&read_probe_) + sizeof(read_probe_);
  hot_[0] = HotRange{reinterpret_cast<const void*>(head), 64};
  hot_[1] = HotRange{&outbox_, to - from};
}

void Connection::written(const Encoded& message, Metrics& metrics) {
  outbox_.completed();
  metrics.bytes_out.fetch_add(message.bytes.size(), std::memory_order_relaxed);
  if (message.message.has_frame()) {
    metrics.frames_out.fetch_add(1, std::memory_order_relaxed);
    if (message.counters) message.counters->delivered.fetch_add(1, std::memory_order_relaxed);
    const int64_t age_us = unix_time_us() - message.received_us;
    metrics.observe_fanout_latency(static_cast<double>(std::max<int64_t>(age_us, 0)) * 1e-6);
  }
}

std::shared_ptr<StreamCounters> Connection::stream_counters() {
  std::lock_guard lock(mu_);
  return counters_;
}

Hub::Hub(const AvatarStore& avatars, Bus& bus, Metrics& metrics, HubLimits limits)
    : avatars_(avatars), bus_(bus), metrics_(metrics), limits_(std::move(limits)), next_participant_(limits_.first_participant_id) {
  bus_.attach(this);
}

Hub::~Hub() { bus_.attach(nullptr); }

void Hub::on_open(const std::shared_ptr<Connection>& c) {
  metrics_.connections_total.fetch_add(1, std::memory_order_relaxed);
  std::lock_guard lock(connections_mu_);
  connections_[c->id()] = c;
}

Handled Hub::on_bytes(const std::shared_ptr<Connection>& c, std::span<const std::byte> bytes) {
  proto::ClientMessage message;
  metrics_.bytes_in.fetch_add(bytes.size(), std::memory_order_relaxed);
  if (!take_token(*c)) return Handled::kRateLimited;
  if (auto refusal = decode_client_message(bytes, limits_.max_message_bytes, message)) return refuse(c, *refusal);
  return dispatch(c, message);
}

Handled Hub::on_message(const std::shared_ptr<Connection>& c, const proto::ClientMessage& message, size_t wire_bytes) {
  metrics_.bytes_in.fetch_add(wire_bytes, std::memory_order_relaxed);
  if (!take_token(*c)) return Handled::kRateLimited;
  if (wire_bytes > limits_.max_message_bytes) {
    return refuse(c, Refusal{proto::ERROR_MESSAGE_TOO_LARGE,
                             fmt::format("message of {} bytes exceeds the limit of {} bytes", wire_bytes, limits_.max_message_bytes)});
  }
  // An empty message (0 bytes on the wire) is checked like any other: it has no body.
  if (auto refusal = check_client_message(message)) return refuse(c, *refusal);
  return dispatch(c, message);
}

bool Hub::on_control_frame(const std::shared_ptr<Connection>& c) {
  metrics_.control_frames_in.fetch_add(1, std::memory_order_relaxed);
  if (take_token(*c)) return true;
  // Closed at once: a peer that floods is not read to the end, so a Disconnect would be lost to
  // the reset anyway; the log and the metric say why.
  disconnect(c, proto::DISCONNECT_POLICY_VIOLATION,
             fmt::format("WebSocket control frames beyond {} messages per second", limits_.max_messages_per_second), true);
  return false;
}

Handled Hub::dispatch(const std::shared_ptr<Connection>& c, const proto::ClientMessage& message) {
  switch (message.body_case()) {
    case proto::ClientMessage::kJoin: return handle_join(c, message.join());
    case proto::ClientMessage::kFrame: return handle_frame(c, message.frame());
    case proto::ClientMessage::kPing: handle_ping(c, message.ping()); return Handled::kAccepted;
    case proto::ClientMessage::kReadCheckAnswer:
      c->read_probe().answered(message.read_check_answer().sequence());
      return Handled::kAccepted;
    case proto::ClientMessage::kLeave: {
      bool joined;
      {
        std::lock_guard lock(c->mu_);
        joined = c->joined_;
      }
      if (!joined) return refuse(c, Refusal{proto::ERROR_NOT_JOINED, "leave: not in a room"});
      leave(c, "left");
      return Handled::kAccepted;
    }
    case proto::ClientMessage::BODY_NOT_SET: break;  // refused by check_client_message
  }
  return refuse(c, Refusal{proto::ERROR_BAD_MESSAGE, "ClientMessage without a body (join, leave, frame or ping)"});
}

bool Hub::take_token(Connection& c) {
  const auto now = Clock::now();
  bool send_error = false;
  {
    std::lock_guard lock(c.mu_);
    const double elapsed = std::chrono::duration<double>(now - c.refill_at_).count();
    c.refill_at_ = now;
    c.tokens_ = std::min(limits_.burst_messages, c.tokens_ + elapsed * limits_.max_messages_per_second);
    if (c.tokens_ >= 1.0) {
      c.tokens_ -= 1.0;
      return true;
    }
    ++c.rate_limited_;
    // One error a second at most, so that refusing does not become a flood of its own.
    if (now - c.last_rate_error_ > std::chrono::seconds(1)) {
      c.last_rate_error_ = now;
      send_error = true;
    }
  }
  metrics_.messages_rate_limited.fetch_add(1, std::memory_order_relaxed);
  if (send_error) {
    send_control(c.shared_from_this(),
                 error_message(Refusal{proto::ERROR_RATE_LIMITED,
                                       fmt::format("more than {} messages per second; messages are being dropped",
                                                   limits_.max_messages_per_second)}));
  }
  return false;
}

Handled Hub::refuse(const std::shared_ptr<Connection>& c, const Refusal& refusal) {
  metrics_.messages_refused.fetch_add(1, std::memory_order_relaxed);
  spdlog::debug("{} {}: refused: {}", c->transport(), c->peer(), refusal.message);
  send_control(c, error_message(refusal));
  return Handled::kRefused;
}

void Hub::send_control(const std::shared_ptr<Connection>& c, SharedMessage message) {
  switch (c->outbox().push_control(std::move(message))) {
    case Outbox::Push::kQueued: c->wake(); break;
    case Outbox::Push::kAppended:
    case Outbox::Push::kReplaced:
    case Outbox::Push::kKeptOlder: break;
    case Outbox::Push::kOverflow:
      disconnect(c, proto::DISCONNECT_SLOW_CONSUMER,
                 fmt::format("more than {} bytes of control messages unsent", limits_.max_control_bytes), true);
      break;
  }
}

std::shared_ptr<Hub::Room> Hub::find_room(const std::string& name) const {
  std::lock_guard lock(rooms_mu_);
  auto it = rooms_.find(name);
  return it == rooms_.end() ? nullptr : it->second;
}

Handled Hub::handle_join(const std::shared_ptr<Connection>& c, const proto::Join& join) {
  if (shutting_down_) return Handled::kAccepted;  // the Disconnect is on its way
  const std::string& room_name = join.room();
  std::optional<Refusal> already;
  {
    std::lock_guard lock(c->mu_);
    if (c->joined_) already = Refusal{proto::ERROR_ALREADY_JOINED, fmt::format("join: already in room '{}' (leave first)", c->room_)};
  }
  if (already) return refuse(c, *already);
  if (!limits_.rooms.empty() && std::find(limits_.rooms.begin(), limits_.rooms.end(), room_name) == limits_.rooms.end()) {
    return refuse(c, Refusal{proto::ERROR_UNKNOWN_ROOM, fmt::format("join: no room '{}' on this server", room_name)});
  }
  const bool publish = !join.avatar_id().empty();
  const bool subscribe = !join.no_subscribe();
  if (join.accept_batches()) c->accepts_batches_.store(true, std::memory_order_relaxed);
  if (join.pose_coding() == proto::POSE_CODING_DELTA) c->outbox().set_delta_coding(true);
  if (join.answers_read_checks()) c->read_probe().enable();
  if (c->claims_) {
    const TokenClaims& claims = *c->claims_;
    if (!claims.allows_room(room_name)) {
      return refuse(c, Refusal{proto::ERROR_PERMISSION_DENIED,
                               fmt::format("join: the token is for room '{}', not '{}'", claims.room, room_name)});
    }
    if (publish && !(claims.grants & kGrantPublish)) {
      return refuse(c, Refusal{proto::ERROR_PERMISSION_DENIED, "join: the token has no publish grant (join without avatar_id to watch)"});
    }
    if (subscribe && !(claims.grants & kGrantSubscribe)) {
      return refuse(c, Refusal{proto::ERROR_PERMISSION_DENIED, "join: the token has no subscribe grant (set no_subscribe to only publish)"});
    }
  }
  Member member;
  if (publish) {
    member.avatar = avatars_.find_listed(join.avatar_id());
    if (!member.avatar) {
      return refuse(c, Refusal{proto::ERROR_UNKNOWN_AVATAR,
                               fmt::format("join: avatar {} is not hosted here (see GET /v1/avatars)", join.avatar_id())});
    }
  }

  const uint32_t id = next_participant_.fetch_add(1);
  member.connection = c;
  member.subscribe = subscribe;
  member.info.set_participant_id(id);
  if (c->claims_) {
    member.info.set_identity(c->claims_->identity);
  } else {
    member.info.set_identity(join.identity().empty() ? fmt::format("guest-{}", id) : join.identity());
  }
  member.info.set_display_name(join.display_name().empty() ? member.info.identity() : join.display_name());
  if (member.avatar) {
    member.info.set_stream_id(id);
    *member.info.mutable_avatar() = member.avatar->info;
  }

  bool created = false;
  std::optional<Admission> admitted;
  {
    std::unique_lock rooms_lock(rooms_mu_);
    auto& slot = rooms_[room_name];
    std::shared_ptr<RecordingWriter> recorder;
    if (!slot) {
      slot = std::make_shared<Room>();
      slot->syncing = true;  // what the other nodes hold of it comes first
      created = true;
      std::lock_guard recordings_lock(recordings_mu_);
      if (auto it = recordings_.find(room_name); it != recordings_.end()) recorder = it->second.writer;
    }
    std::shared_ptr<Room> room = slot;
    // The room is locked before the map is released, so that a last leave cannot erase it between.
    std::lock_guard room_lock(room->mu);
    rooms_lock.unlock();
    if (recorder) attach_recorder_locked(*room, room_name, recorder);
    if (room->syncing) {
      room->pending.push_back(std::move(member));
    } else {
      admitted = admit_locked(*room, room_name, std::move(member));
    }
  }
  if (created) {
    bus_.watch_room(room_name, [this, room_name](RemoteRoomState state) { on_room_synced(room_name, std::move(state)); });
  }
  if (admitted) finish_admission(std::move(*admitted));
  return Handled::kAccepted;
}

Hub::Admission Hub::admit_locked(Room& room, const std::string& room_name, Member member) {
  Admission a;
  a.connection = member.connection;
  a.info = member.info;
  a.room = room_name;
  Connection& c = *member.connection;
  if (room.members.size() >= limits_.max_participants_per_room) {
    a.refusal = Refusal{proto::ERROR_ROOM_FULL,
                        fmt::format("join: room '{}' is full ({} participants)", room_name, limits_.max_participants_per_room)};
    return a;
  }
  {
    std::lock_guard lock(c.mu_);
    if (c.closed_) {
      a.gone = true;
      return a;
    }
    c.joined_ = true;
    c.room_ = room_name;
    c.participant_id_ = member.info.participant_id();
    c.stream_id_ = member.info.stream_id();
    c.last_sequence_ = 0;
    c.counters_ = member.avatar ? std::make_shared<StreamCounters>() : nullptr;
  }
  const bool subscribe = member.subscribe;
  if (subscribe && room.viewers++ == 0) bus_.watch_frames(room_name, true);
  // Every publisher is on the roster; watchers only while few, so that a large audience neither
  // floods every member with joins nor makes each Welcome grow with it.
  const bool watcher = member.info.stream_id() == 0;
  member.announced = !watcher || room.announced_watchers < limits_.roster_watchers;
  if (watcher && member.announced) ++room.announced_watchers;
  a.announced = member.announced;
  const uint32_t joiner = member.info.participant_id();
  if (subscribe) room.fanout.push_back(Room::Viewer{member.connection, member.info.stream_id(), member.connection->hot()});
  room.members[joiner] = std::move(member);
  proto::ServerMessage welcome_message;
  auto& welcome = *welcome_message.mutable_welcome();
  welcome.set_participant_id(a.info.participant_id());
  welcome.set_room(room_name);
  for (const auto& [pid, m] : room.members) {
    if (m.announced || pid == joiner) *welcome.add_participants() = m.info;
  }
  for (const auto& [pid, m] : room.remote) *welcome.add_participants() = m.info;
  if (subscribe) {
    for (const auto& [sid, frame] : room.latest) *welcome.add_latest_frames() = frame->message.frame();
  }
  welcome.set_server_time_us(unix_time_us());
  welcome.set_max_message_bytes(static_cast<uint32_t>(limits_.max_message_bytes));
  welcome.set_max_messages_per_second(static_cast<uint32_t>(limits_.max_messages_per_second));
  // Pushed under the room lock: no frame of this room can reach the joiner before its Welcome.
  a.pushed = c.outbox().push_control(encode(std::move(welcome_message)));
  return a;
}

void Hub::finish_admission(Admission a) {
  const auto& c = a.connection;
  if (a.gone) {  // the connection closed meanwhile: nothing joined
    drop_room_if_empty(a.room);
    return;
  }
  if (a.refusal) {
    refuse(c, *a.refusal);
    drop_room_if_empty(a.room);
    return;
  }
  if (a.pushed == Outbox::Push::kQueued) c->wake();
  if (a.pushed == Outbox::Push::kOverflow) {
    disconnect(c, proto::DISCONNECT_SLOW_CONSUMER, "control messages unsent past the bound", true);
    return;
  }
  spdlog::info("{} {}: '{}' joined room '{}' as participant {}{}", c->transport(), c->peer(), a.info.identity(), a.room,
               a.info.participant_id(), a.info.has_avatar() ? fmt::format(" publishing {}", a.info.avatar().name()) : std::string());
  if (!a.announced) return;  // a watcher past the roster's bound joins silently
  proto::ServerMessage joined;
  *joined.mutable_participant_joined()->mutable_participant() = a.info;
  bus_.publish_event(a.room, encode(std::move(joined)));
}

void Hub::on_room_synced(const std::string& room_name, RemoteRoomState state) {
  auto room = find_room(room_name);
  if (!room) return;
  std::vector<Admission> admitted;
  {
    std::lock_guard lock(room->mu);
    // Events that arrived during the sync are newer than the snapshots: they win.
    for (auto& [info, node] : state.participants) {
      const uint32_t pid = info.participant_id();
      if (room->left_while_syncing.count(pid) || room->members.count(pid) || room->remote.count(pid)) continue;
      room->remote[pid] = RemoteMember{info, node};
    }
    for (auto& frame : state.latest_frames) {
      const uint32_t stream = frame.stream_id();
      if (room->left_while_syncing.count(stream)) continue;
      auto it = room->latest.find(stream);
      if (it != room->latest.end() && it->second->message.frame().sequence() >= frame.sequence()) continue;
      proto::ServerMessage m;
      *m.mutable_frame() = frame;
      room->latest[stream] = encode(std::move(m));
    }
    room->syncing = false;
    room->left_while_syncing.clear();
    for (auto& member : room->pending) admitted.push_back(admit_locked(*room, room_name, std::move(member)));
    room->pending.clear();
  }
  for (auto& a : admitted) finish_admission(std::move(a));
  drop_room_if_empty(room_name);
}

Handled Hub::handle_frame(const std::shared_ptr<Connection>& c, const proto::PoseFrame& frame) {
  std::string room;
  uint32_t stream = 0;
  std::shared_ptr<StreamCounters> counters;
  std::optional<Refusal> refusal;
  {
    std::lock_guard lock(c->mu_);
    if (!c->joined_) {
      refusal = Refusal{proto::ERROR_NOT_JOINED, "frame: join a room first"};
    } else if (c->stream_id_ == 0) {
      refusal = Refusal{proto::ERROR_NOT_PUBLISHING, "frame: this participant joined without an avatar_id, so it has no stream"};
    } else if (c->last_sequence_ != 0 && frame.sequence() <= c->last_sequence_) {
      refusal = Refusal{proto::ERROR_INVALID_FRAME,
                        fmt::format("frame.sequence: {} does not increase (last {})", frame.sequence(), c->last_sequence_)};
    } else {
      c->last_sequence_ = frame.sequence();
      room = c->room_;
      stream = c->stream_id_;
      counters = c->counters_;
    }
  }
  if (refusal) {
    metrics_.frames_refused.fetch_add(1, std::memory_order_relaxed);
    return refuse(c, *refusal);
  }
  proto::ServerMessage out;
  proto::PoseFrame& f = *out.mutable_frame();
  f = frame;
  f.set_stream_id(stream);
  f.set_server_delay_us(unix_time_us() - f.capture_time_us());
  metrics_.frames_in.fetch_add(1, std::memory_order_relaxed);
  bus_.publish_frame(room, encode(std::move(out), std::move(counters)));
  return Handled::kAccepted;
}

void Hub::handle_ping(const std::shared_ptr<Connection>& c, const proto::Ping& ping) {
  proto::ServerMessage m;
  m.mutable_pong()->set_client_time_us(ping.client_time_us());
  m.mutable_pong()->set_server_time_us(unix_time_us());
  send_control(c, encode(std::move(m)));
}

void Hub::on_bus_frame(const std::string& room_name, const SharedMessage& frame) {
  auto room = find_room(room_name);
  if (!room) return;
  const uint32_t stream = frame->message.frame().stream_id();
  const auto now = Clock::now();
  std::vector<std::shared_ptr<Connection>> slow;
  {
    std::lock_guard lock(room->mu);
    room->latest[stream] = frame;
    if (room->recorder) room->recorder->append(RecordType::kFrame, unix_time_us(), frame->message.frame());
    // The fixed-point forms, coded once for the room's viewers that take deltas, when it has any.
    SharedCodedFrame coded;
    bool coded_yet = false;
    const auto& fanout = room->fanout;
    const size_t n = fanout.size();
    // The loop touches each viewer's outbox (the connection's ranges); its wake, the rest.
    for (size_t i = 0; i < n && i < kPrefetchAhead; ++i) prefetch_hot(fanout[i].hot, 2);
    for (size_t i = 0; i < n; ++i) {
      if (i + kPrefetchAhead < n) prefetch_hot(fanout[i + kPrefetchAhead].hot, 2);
      const auto& viewer = fanout[i];
      if (viewer.stream_id == stream) continue;
      Connection& c = *viewer.connection;
      if (c.outbox().stalled(now, limits_.slow_timeout)) {
        slow.push_back(viewer.connection);
        continue;
      }
      if (!coded_yet && c.outbox().delta_coding()) {
        coded = room->coders.try_emplace(stream).first->second.encode(frame, now);
        coded_yet = true;
      }
      const auto& group = c.wake_group();
      switch (c.outbox().push_frame(stream, frame, coded, group && group->windowed() && !c.holding_writes())) {
        case Outbox::Push::kQueued:
          if (group) {
            group->add(viewer.connection);
          } else {
            c.wake();
          }
          break;
        case Outbox::Push::kKeptOlder:  // the stream's next frame came inside the window: no replacing, write now
          c.wake();
          break;
        case Outbox::Push::kReplaced: metrics_.frames_dropped.fetch_add(1, std::memory_order_relaxed); break;
        case Outbox::Push::kAppended:
        case Outbox::Push::kOverflow: break;
      }
    }
  }
  for (auto& c : slow) disconnect_stalled(c);
}

void Hub::on_bus_event(const std::string& room_name, const SharedMessage& event, const std::string& origin_node) {
  auto room = find_room(room_name);
  if (!room) return;
  uint32_t origin = 0;
  if (event->message.has_participant_joined()) origin = event->message.participant_joined().participant().participant_id();
  std::vector<std::shared_ptr<Connection>> targets;
  {
    std::lock_guard lock(room->mu);
    if (!origin_node.empty()) {
      if (event->message.has_participant_joined()) {
        const auto& p = event->message.participant_joined().participant();
        if (room->members.count(p.participant_id())) {
          spdlog::error("participant id {} joined on node {} is also a participant here; ignoring the remote one",
                        p.participant_id(), origin_node);
          return;
        }
        room->remote[p.participant_id()] = RemoteMember{p, origin_node};
      } else if (event->message.has_participant_left()) {
        const auto& left = event->message.participant_left();
        room->remote.erase(left.participant_id());
        if (room->syncing) {
          room->left_while_syncing.insert(left.participant_id());
          if (left.stream_id() != 0) room->left_while_syncing.insert(left.stream_id());
        }
      }
    }
    if (room->recorder) {
      if (event->message.has_participant_joined()) {
        room->recorder->append(RecordType::kJoined, unix_time_us(), event->message.participant_joined().participant());
      } else if (event->message.has_participant_left()) {
        room->recorder->append(RecordType::kLeft, unix_time_us(), event->message.participant_left());
      }
    }
    if (event->message.has_participant_left()) {
      const uint32_t stream = event->message.participant_left().stream_id();
      if (stream != 0) {
        room->latest.erase(stream);
        room->coders.erase(stream);
      }
      // A frame still unsent when its stream leaves is discarded (the ParticipantLeft, control,
      // would overtake it) and counted with the replaced ones: no frame goes missing uncounted.
      size_t discarded = 0;
      for (auto& [pid, member] : room->members) discarded += member.connection->outbox().drop_stream(stream);
      if (discarded > 0) metrics_.frames_dropped.fetch_add(discarded, std::memory_order_relaxed);
    }
    for (auto& [pid, member] : room->members) {
      if (pid != origin) targets.push_back(member.connection);
    }
  }
  for (auto& c : targets) send_control(c, event);
}

proto::RoomSnapshot Hub::room_snapshot(const std::string& room_name) {
  proto::RoomSnapshot snapshot;
  auto room = find_room(room_name);
  if (!room) return snapshot;
  std::lock_guard lock(room->mu);
  for (const auto& [pid, member] : room->members) {
    if (!member.announced) continue;
    *snapshot.add_participants() = member.info;
    const uint32_t stream = member.info.stream_id();
    if (stream == 0) continue;
    auto it = room->latest.find(stream);
    if (it != room->latest.end()) *snapshot.add_latest_frames() = it->second->message.frame();
  }
  return snapshot;
}

void Hub::on_node_lost(const std::string& node) {
  std::vector<std::pair<std::string, std::shared_ptr<Room>>> rooms;
  {
    std::lock_guard lock(rooms_mu_);
    for (auto& [name, room] : rooms_) rooms.emplace_back(name, room);
  }
  for (auto& [name, room] : rooms) {
    std::vector<proto::Participant> lost;
    {
      std::lock_guard lock(room->mu);
      for (auto it = room->remote.begin(); it != room->remote.end();) {
        if (it->second.node == node) {
          lost.push_back(it->second.info);
          it = room->remote.erase(it);
        } else {
          ++it;
        }
      }
    }
    for (const auto& p : lost) {
      spdlog::warn("room '{}': participant {} was on node {}, which stopped answering", name, p.participant_id(), node);
      proto::ServerMessage left;
      left.mutable_participant_left()->set_participant_id(p.participant_id());
      left.mutable_participant_left()->set_stream_id(p.stream_id());
      left.mutable_participant_left()->set_reason("its server node was lost");
      // Delivered here only: the lost node's participants are gone for every node, and each sees it.
      on_bus_event(name, encode(std::move(left)), {});
    }
  }
}

void Hub::leave(const std::shared_ptr<Connection>& c, std::string_view reason) {
  std::string room_name;
  uint32_t participant = 0, stream = 0;
  {
    std::lock_guard lock(c->mu_);
    if (!c->joined_) return;
    c->joined_ = false;
    room_name = c->room_;
    participant = c->participant_id_;
    stream = c->stream_id_;
    c->stream_id_ = 0;
    c->participant_id_ = 0;
  }
  auto room = find_room(room_name);
  if (!room) return;
  bool announced = false;
  {
    std::lock_guard lock(room->mu);
    auto it = room->members.find(participant);
    if (it != room->members.end()) {
      if (it->second.subscribe && --room->viewers == 0) bus_.watch_frames(room_name, false);  // no recorder either
      announced = it->second.announced;
      if (announced && it->second.info.stream_id() == 0) --room->announced_watchers;
      auto& fanout = room->fanout;
      const auto viewer = std::find_if(fanout.begin(), fanout.end(),
                                       [&](const Room::Viewer& v) { return v.connection == it->second.connection; });
      if (viewer != fanout.end()) {
        *viewer = std::move(fanout.back());
        fanout.pop_back();
      }
      room->members.erase(it);
    }
  }
  spdlog::info("{} {}: participant {} left room '{}' ({})", c->transport(), c->peer(), participant, room_name, reason);
  if (!announced) {
    drop_room_if_empty(room_name);
    return;
  }
  proto::ServerMessage left;
  left.mutable_participant_left()->set_participant_id(participant);
  left.mutable_participant_left()->set_stream_id(stream);
  left.mutable_participant_left()->set_reason(std::string(reason));
  bus_.publish_event(room_name, encode(std::move(left)));
  drop_room_if_empty(room_name);
}

void Hub::drop_room_if_empty(const std::string& room_name) {
  bool erased = false;
  {
    std::lock_guard lock(rooms_mu_);
    auto it = rooms_.find(room_name);
    if (it != rooms_.end()) {
      Room& room = *it->second;
      std::lock_guard room_lock(room.mu);
      // A room still syncing is kept: its joiners are waiting, and its sync will come back here.
      if (room.members.empty() && room.pending.empty() && !room.syncing) {
        rooms_.erase(it);
        erased = true;
      }
    }
  }
  if (erased) bus_.unwatch_room(room_name);
}

void Hub::disconnect(const std::shared_ptr<Connection>& c, proto::DisconnectReason reason, const std::string& message,
                     bool abort_now) {
  {
    std::lock_guard lock(c->mu_);
    if (c->closed_) return;
    c->closed_ = true;
  }
  switch (reason) {
    case proto::DISCONNECT_SLOW_CONSUMER: metrics_.slow_disconnects.fetch_add(1, std::memory_order_relaxed); break;
    case proto::DISCONNECT_POLICY_VIOLATION: metrics_.policy_disconnects.fetch_add(1, std::memory_order_relaxed); break;
    default: break;
  }
  spdlog::warn("{} {}: disconnecting: {}", c->transport(), c->peer(), message);
  leave(c, message);
  proto::ServerMessage m;
  m.mutable_disconnect()->set_reason(reason);
  m.mutable_disconnect()->set_message(message);
  c->outbox().push_final(encode(std::move(m)));
  if (abort_now) {
    c->abort();
  } else {
    c->wake();
  }
}

void Hub::disconnect_stalled(const std::shared_ptr<Connection>& c) {
  disconnect(c, proto::DISCONNECT_SLOW_CONSUMER,
             fmt::format("a write has waited more than {} ms: the connection is not reading", limits_.slow_timeout.count()),
             true);
}

void Hub::on_unread_bytes(const std::shared_ptr<Connection>& c, size_t unread, Clock::time_point now) {
  bool slow = false;
  {
    std::lock_guard lock(c->mu_);
    if (unread <= limits_.max_unread_bytes) {
      c->unread_since_.reset();
    } else if (!c->unread_since_) {
      c->unread_since_ = now;
    } else {
      slow = now - *c->unread_since_ > limits_.slow_timeout;
    }
  }
  if (!slow) return;
  // The socket still takes writes, so the Disconnect can go out ahead of the close.
  disconnect(c, proto::DISCONNECT_SLOW_CONSUMER,
             fmt::format("{} bytes sent but not read for more than {} ms: the connection is not reading", unread,
                         limits_.slow_timeout.count()),
             false);
}

void Hub::on_idle_timeout(const std::shared_ptr<Connection>& c) {
  metrics_.idle_disconnects.fetch_add(1, std::memory_order_relaxed);
  spdlog::warn("{} {}: closed: no sign of life within the idle timeout", c->transport(), c->peer());
}

void Hub::on_close(const std::shared_ptr<Connection>& c, std::string_view why) {
  {
    std::lock_guard lock(c->mu_);
    c->closed_ = true;
  }
  leave(c, why);
  std::lock_guard lock(connections_mu_);
  connections_.erase(c->id());
}

std::vector<std::shared_ptr<Connection>> Hub::all_connections() const {
  std::vector<std::shared_ptr<Connection>> all;
  std::lock_guard lock(connections_mu_);
  for (auto& [id, weak] : connections_) {
    if (auto c = weak.lock()) all.push_back(std::move(c));
  }
  return all;
}

void Hub::shutdown(std::string_view message) {
  shutting_down_ = true;
  for (auto& c : all_connections()) disconnect(c, proto::DISCONNECT_SHUTTING_DOWN, std::string(message), false);
}

void Hub::announce_avatars(const proto::AvatarList& avatars) {
  proto::ServerMessage m;
  *m.mutable_avatars_changed() = avatars;
  const SharedMessage message = encode(std::move(m));
  for (auto& c : all_connections()) send_control(c, message);
}

Clock::duration Hub::read_check_interval() const {
  return std::max<Clock::duration>(limits_.slow_timeout / 4, std::chrono::milliseconds(20));
}

void Hub::sweep() {
  const auto now = Clock::now();
  // Draining, a peer that does not read is not waited for: its Disconnect is already queued.
  const auto bound = shutting_down_ ? std::min<Clock::duration>(limits_.slow_timeout, std::chrono::milliseconds(500))
                                    : Clock::duration(limits_.slow_timeout);
  // Every quarter of the slow timeout: a reading peer's oldest unconfirmed write is then at most
  // that old plus a round trip. Half of it (one check a second at 2 s) was cheaper, but a peer
  // reading at half its frame rate fell a whole interval behind before its first check, and its
  // catching up from that (WebSocket sessions hold their writes meanwhile: ws_session.cpp) took it
  // to the bound; at 2 s a check costs two pings and pongs per connection a second.
  const auto check_interval = read_check_interval();
  // A transport that starts its checks as it writes (WebSocket: the ping goes out in the write)
  // does so within a frame interval of the check falling due; the sweep starts one for it only
  // once it has written nothing for a quarter interval more (its last write still unconfirmed).
  const auto fallback_interval = check_interval + check_interval / 4;
  std::vector<std::shared_ptr<Connection>> stalled;
  std::vector<std::pair<std::shared_ptr<Connection>, Clock::duration>> behind;
  for (auto& c : all_connections()) {
    if (c->outbox().stalled(now, bound)) {
      stalled.push_back(std::move(c));
      continue;
    }
    ReadProbe& probe = c->read_probe();
    if (!probe.enabled()) continue;
    // Cut once something sent has waited past the bound unconfirmed, and the peer has had half
    // the bound to answer the check that is out (a check that could not be sent is sent first).
    if (const auto b = probe.behind(now); b > bound && probe.unanswered(now) >= bound / 2) {
      behind.emplace_back(std::move(c), b);
    } else if (auto sequence = probe.start(now, c->checks_as_it_writes() ? fallback_interval : check_interval)) {
      c->send_read_check(*sequence);
    }
  }
  // A connection already told to go (its Disconnect queued) gets one more slow timeout to take
  // it (none while draining), then is closed without it.
  const auto grace = shutting_down_ ? Clock::duration::zero() : Clock::duration(limits_.slow_timeout);
  auto is_closed = [](Connection& c) {
    std::lock_guard lock(c.mu_);
    return c.closed_;
  };
  for (auto& c : stalled) {
    if (!is_closed(*c)) {
      disconnect_stalled(c);
    } else if (c->outbox().stalled(now, bound + grace)) {
      c->abort();  // its Disconnect cannot be written either
    }
  }
  for (auto& [c, b] : behind) {
    if (is_closed(*c)) {
      if (b > bound + grace) c->abort();
      continue;
    }
    // The socket still takes writes: the Disconnect goes out ahead of the close.
    disconnect(c, proto::DISCONNECT_SLOW_CONSUMER,
               fmt::format("nothing sent in the last {} ms was read (limit {} ms): the connection is not reading",
                           std::chrono::duration_cast<std::chrono::milliseconds>(b).count(), limits_.slow_timeout.count()),
               false);
  }
}

void ReadProbe::on_write(Clock::time_point now) {
  if (!enabled()) return;
  std::lock_guard lock(mu_);
  if (!oldest_) oldest_ = now;
  if (out_ && !after_check_) after_check_ = now;
}

std::optional<uint64_t> ReadProbe::start(Clock::time_point now, Clock::duration interval) {
  std::lock_guard lock(mu_);
  if (out_ || !oldest_ || now - sent_ < interval) return std::nullopt;
  out_ = true;
  after_check_.reset();
  sent_ = now;
  // Unpredictable, so a peer that does not read cannot answer checks it never saw.
  thread_local std::mt19937_64 rng{std::random_device{}()};
  sequence_ = rng();
  return sequence_;
}

bool ReadProbe::answered(uint64_t sequence) {
  std::lock_guard lock(mu_);
  if (!out_ || sequence != sequence_) return false;
  out_ = false;
  oldest_ = after_check_;
  after_check_.reset();
  return true;
}

void ReadProbe::withdraw(uint64_t sequence) {
  std::lock_guard lock(mu_);
  if (!out_ || sequence != sequence_) return;
  out_ = false;
  after_check_.reset();
  sent_ = {};
}

Clock::duration ReadProbe::unanswered(Clock::time_point now) const {
  std::lock_guard lock(mu_);
  return out_ ? now - sent_ : Clock::duration::zero();
}

Clock::duration ReadProbe::behind(Clock::time_point now) const {
  std::lock_guard lock(mu_);
  return oldest_ ? now - *oldest_ : Clock::duration::zero();
}

// ---- recordings ----------------------------------------------------------------------------------

void Hub::configure_recordings(RecordingConfig config) {
  std::lock_guard lock(recordings_mu_);
  recording_config_ = std::move(config);
}

void Hub::attach_recorder_locked(Room& room, const std::string& room_name, const std::shared_ptr<RecordingWriter>& writer) {
  if (room.recorder == writer) return;
  room.recorder = writer;
  // The recorder watches the room's frames like a viewer (across nodes, the bus sends them here).
  if (room.viewers++ == 0) bus_.watch_frames(room_name, true);
  // Who is there now, and where their streams stand: a replay starts from this.
  const int64_t now = unix_time_us();
  for (const auto& [pid, m] : room.members) {
    if (m.announced) writer->append(RecordType::kPresent, now, m.info);
  }
  for (const auto& [pid, m] : room.remote) writer->append(RecordType::kPresent, now, m.info);
  for (const auto& [sid, frame] : room.latest) writer->append(RecordType::kFrame, now, frame->message.frame());
}

proto::RecordingInfo Hub::live_info(const ActiveRecording& r) const {
  proto::RecordingInfo info = r.info;
  info.set_frames(r.writer->frames());
  info.set_frames_dropped(r.writer->frames_dropped());
  info.set_streams(r.writer->streams());
  info.set_size_bytes(r.writer->bytes_written());
  info.set_end_time_us(unix_time_us());
  info.set_active(r.writer->error().empty());
  if (!r.writer->error().empty()) info.set_stopped(r.writer->error());
  return info;
}

core::Result<proto::RecordingInfo> Hub::start_recording(const std::string& room_name, const std::string& by) {
  if (auto refusal = check_room_name(room_name)) return core::make_error("{}", refusal->message);
  // A recording that stopped on a write error (a full disk) records nothing more: it is ended
  // (its file keeps what it has) and a new one starts, rather than answering with the dead one.
  std::string dead;
  {
    std::lock_guard lock(recordings_mu_);
    if (auto it = recordings_.find(room_name); it != recordings_.end()) dead = it->second.writer->error();
  }
  if (!dead.empty()) {
    spdlog::warn("room '{}': its recording had stopped ({}); starting a new one", room_name, dead);
    (void)stop_recording(room_name, fmt::format("{} (after a write error: {})", by, dead));
  }
  std::shared_ptr<RecordingWriter> writer;
  proto::RecordingInfo info;
  {
    std::lock_guard lock(recordings_mu_);
    if (auto it = recordings_.find(room_name); it != recordings_.end()) return live_info(it->second);
    if (recording_config_.dir.empty()) return core::make_error("this server records nothing (no --recordings directory)");
    std::error_code ec;
    std::filesystem::create_directories(recording_config_.dir, ec);
    if (ec) return core::make_error("recordings directory {}: {}", recording_config_.dir.string(), ec.message());
    const int64_t now = unix_time_us();
    const std::time_t seconds = static_cast<std::time_t>(now / 1'000'000);
    std::tm utc{};
    gmtime_r(&seconds, &utc);
    char stamp[32];
    std::strftime(stamp, sizeof(stamp), "%Y%m%dT%H%M%SZ", &utc);
    std::string id = fmt::format("{}-{}", room_name, stamp);
    for (int n = 2; recording_ids_.count(id) || std::filesystem::exists(recording_config_.dir / (id + kRecordingExtension)); ++n) {
      id = fmt::format("{}-{}-{}", room_name, stamp, n);
    }
    proto::RecordingStart start;
    start.set_format_version(kRecordingVersion);
    start.set_room(room_name);
    start.set_node_id(recording_config_.node_id);
    start.set_start_time_us(now);
    start.set_software("splatcast-server");
    auto created = RecordingWriter::create(recording_config_.dir / (id + kRecordingExtension), start, recording_config_.writer);
    if (!created) return created.error();
    writer = std::move(*created);
    recording_ids_.insert(id);
    info.set_id(id);
    info.set_room(room_name);
    info.set_url("/v1/recordings/" + id);
    info.set_start_time_us(now);
    info.set_node_id(recording_config_.node_id);
    recordings_[room_name] = ActiveRecording{writer, info};
  }
  if (auto room = find_room(room_name)) {
    std::lock_guard lock(room->mu);
    attach_recorder_locked(*room, room_name, writer);
  }
  metrics_.recordings_started.fetch_add(1, std::memory_order_relaxed);
  spdlog::info("recording room '{}' to {} (asked by {})", room_name, writer->path().string(), by);
  info.set_active(true);
  return info;
}

core::Result<proto::RecordingInfo> Hub::stop_recording(const std::string& room_name, const std::string& by) {
  ActiveRecording r;
  {
    std::lock_guard lock(recordings_mu_);
    auto it = recordings_.find(room_name);
    if (it == recordings_.end()) return core::make_error("room '{}' is not being recorded", room_name);
    r = std::move(it->second);
    recordings_.erase(it);
  }
  if (auto room = find_room(room_name)) {
    std::lock_guard lock(room->mu);
    if (room->recorder == r.writer) {
      room->recorder.reset();
      if (--room->viewers == 0) bus_.watch_frames(room_name, false);
    }
  }
  r.writer->close(fmt::format("stopped by {}", by));
  proto::RecordingInfo info = live_info(r);
  info.set_active(false);
  info.set_complete(r.writer->error().empty());
  spdlog::info("recording of room '{}' stopped by {}: {} frames, {} dropped, {} bytes in {}", room_name, by, info.frames(),
               info.frames_dropped(), info.size_bytes(), r.writer->path().string());
  return info;
}

void Hub::stop_all_recordings(const std::string& reason) {
  std::vector<std::string> rooms;
  {
    std::lock_guard lock(recordings_mu_);
    for (const auto& [room, r] : recordings_) rooms.push_back(room);
  }
  for (const auto& room : rooms) (void)stop_recording(room, reason);
}

std::optional<std::filesystem::path> Hub::recording_path(const std::string& id) const {
  if (!valid_recording_id(id)) return std::nullopt;
  std::lock_guard lock(recordings_mu_);
  if (recording_config_.dir.empty()) return std::nullopt;
  auto path = recording_config_.dir / (id + kRecordingExtension);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return std::nullopt;
  return path;
}

std::vector<proto::RecordingInfo> Hub::list_recordings(size_t limit) {
  std::filesystem::path dir;
  std::map<std::string, proto::RecordingInfo> active;  // by id
  {
    std::lock_guard lock(recordings_mu_);
    dir = recording_config_.dir;
    for (const auto& [room, r] : recordings_) active[r.info.id()] = live_info(r);
  }
  std::vector<proto::RecordingInfo> out;
  std::error_code ec;
  if (dir.empty() || !std::filesystem::is_directory(dir, ec)) {
    for (auto& [id, info] : active) out.push_back(std::move(info));
    return out;
  }
  std::vector<std::filesystem::directory_entry> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.path().extension() == kRecordingExtension && entry.is_regular_file(ec) && valid_recording_id(entry.path().stem().string())) {
      files.push_back(entry);
    }
  }
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) { return a.path().stem() > b.path().stem(); });
  if (files.size() > limit) files.resize(limit);
  for (const auto& f : files) {
    const std::string id = f.path().stem().string();
    if (auto it = active.find(id); it != active.end()) {
      out.push_back(it->second);
      continue;
    }
    const uint64_t size = f.file_size(ec);
    const auto mtime = f.last_write_time(ec);
    {
      std::lock_guard lock(recordings_mu_);
      auto c = summaries_.find(id);
      if (c != summaries_.end() && c->second.size == size && c->second.mtime == mtime) {
        out.push_back(c->second.info);
        continue;
      }
    }
    // Read outside the lock: a long file takes a while, and nothing else waits for it.
    auto info = summarize_recording(f.path());
    if (!info) {
      proto::RecordingInfo bad;
      bad.set_id(id);
      bad.set_url("/v1/recordings/" + id);
      bad.set_size_bytes(size);
      bad.set_stopped(info.message());
      out.push_back(std::move(bad));
      continue;
    }
    std::lock_guard lock(recordings_mu_);
    summaries_[id] = SummaryCache{size, mtime, *info};
    out.push_back(std::move(*info));
  }
  return out;
}

size_t Hub::connection_count() const {
  std::lock_guard lock(connections_mu_);
  return connections_.size();
}

int64_t Hub::room_count() const {
  std::lock_guard lock(rooms_mu_);
  return static_cast<int64_t>(rooms_.size());
}

int64_t Hub::participant_count() const {
  std::vector<std::shared_ptr<Room>> rooms;
  {
    std::lock_guard lock(rooms_mu_);
    for (auto& [name, room] : rooms_) rooms.push_back(room);
  }
  int64_t n = 0;
  for (auto& room : rooms) {
    std::lock_guard lock(room->mu);
    n += static_cast<int64_t>(room->members.size());
  }
  return n;
}

}  // namespace splatcast::server
