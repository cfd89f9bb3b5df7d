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
#include <filesystem>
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
#include "splatcast/server/prefetch.h"
#include "splatcast/protocol/outbox.h"
#include "splatcast/protocol/pose_coding.h"
#include "splatcast/protocol/protocol.h"
#include "splatcast/protocol/recording.h"
#include "splatcast/protocol/token.h"

namespace splatcast::server {
// The server is built on the wire protocol (splatcast::protocol): its names are used unqualified here.
using namespace ::splatcast::protocol;
}  // namespace splatcast::server

namespace splatcast::server {

struct HubLimits {
  size_t max_message_bytes = 4096;          // one ClientMessage
  double max_messages_per_second = 240;     // per connection, token bucket
  double burst_messages = 480;
  size_t max_control_bytes = 1 << 20;       // reliable messages queued per connection
  std::chrono::milliseconds slow_timeout{2000};
  size_t max_unread_bytes = 64 * 1024;      // sent but not read by the peer, for slow_timeout: slow
  size_t max_participants_per_room = 4096;
  // Watchers (participants that publish nothing) announced to the room per node: past this many,
  // they join silently, so an audience costs O(N) and not O(N^2) roster messages (decisions.md).
  size_t roster_watchers = 32;
  std::vector<std::string> rooms;           // when non-empty, the only rooms that exist
  uint32_t first_participant_id = 1;        // several nodes: each starts elsewhere (see decisions)
};

/// Where and how rooms are recorded (docs/recording.md).
struct RecordingConfig {
  std::filesystem::path dir;        // .scr files; created when the first recording starts
  std::string node_id;              // written into each recording's start record
  RecordingWriterOptions writer;
};

/// What the hub made of one client message.
enum class Handled {
  kAccepted,     // dispatched (a frame entered the room, a join was taken, a ping answered)
  kRefused,      // answered with an Error naming the problem
  kRateLimited,  // dropped unread: the connection is over its message rate
};

class Hub;

// Whether a peer reads what it is sent, in time (DESIGN §7: "a subscriber that stays behind past a
// bound is disconnected"). A transport that can make its peer confirm a read — a WebSocket ping,
// answered by a pong once the peer's WebSocket has read up to it; a ServerMessage.read_check on
// gRPC — notes each write it starts, sends a check now and then, and notes the answer: whatever was
// written before an answered check has been read. The hub's sweep cuts a connection whose oldest
// unconfirmed write has waited past the slow timeout, at any frame rate (bytes unread would take
// 14 s to pile up at 30 Hz). Thread-safe.
class ReadProbe {
 public:
  void enable() { enabled_.store(true, std::memory_order_relaxed); }
  bool enabled() const { return enabled_.load(std::memory_order_relaxed); }
  /// A write starts now.
  void on_write(Clock::time_point now);
  /// The sequence (random) of a check to send now: writes wait for confirmation, no check is out,
  /// and the last went out at least `interval` ago.
  std::optional<uint64_t> start(Clock::time_point now, Clock::duration interval);
  /// The peer answered check `sequence`; false (ignored) for anything but the check that is out.
  bool answered(uint64_t sequence);
  /// Check `sequence` could not be sent: none is out, and the next may start at once.
  void withdraw(uint64_t sequence);
  /// How long the oldest write not yet confirmed has waited; zero when all are.
  Clock::duration behind(Clock::time_point now) const;
  /// How long the check that is out has waited for its answer; zero when none is out.
  Clock::duration unanswered(Clock::time_point now) const;

 private:
  std::atomic<bool> enabled_{false};
  mutable std::mutex mu_;
  std::optional<Clock::time_point> oldest_;       // the oldest unconfirmed write
  std::optional<Clock::time_point> after_check_;  // the first write after the check that is out
  bool out_ = false;
  uint64_t sequence_ = 0;
  Clock::time_point sent_{};
};

class Connection;

/// The connections one I/O thread serves. A frame fanned out to a room hands each such thread, in
/// one run, the connections it woke there, instead of one post per connection; on its thread the
/// group then calls each one's wake_here(). Thread-safe; the transport that owns the thread says
/// how a run is scheduled on it.
class WakeGroup : public std::enable_shared_from_this<WakeGroup> {
 public:
  virtual ~WakeGroup() = default;
  /// Queues `c` to be woken on the group's thread; the first one since the last run schedules one.
  void add(const std::shared_ptr<Connection>& c);
  /// On the group's thread: wakes everything queued so far that is still open.
  void run();
  /// Runs wait for a window after the first wake (the fan-out then keeps a stream's older frame
  /// that only waits for it, and wakes its connection at once: Outbox::push_frame's keep_older).
  virtual bool windowed() const { return false; }

 protected:
  /// Arranges for run() on the group's thread.
  virtual void schedule() = 0;

 private:
  // Weak: a queued wake keeps no connection alive (and the connections own their group). Each
  // carries where its connection's hot state lies, read while it was alive, so that the run can
  // prefetch the next ones' without touching a connection that may be gone.
  struct Queued {
    std::weak_ptr<Connection> connection;
    HotRanges hot;
  };
  std::mutex mu_;
  std::vector<Queued> pending_;  // guarded by mu_
  bool scheduled_ = false;       // guarded by mu_
  std::vector<Queued> running_;  // the group's thread only
};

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
  /// wake(), called on the thread of the connection's wake group (when it has one).
  virtual void wake_here() { wake(); }
  /// The I/O thread this connection writes on, when the transport has such threads (WebSocket):
  /// the fan-out wakes it through the group. Null: wake() one by one.
  const std::shared_ptr<WakeGroup>& wake_group() const { return wake_group_; }
  /// Close now without draining the outbox (a peer that does not read). Thread-safe.
  virtual void abort() = 0;
  /// Sends read check `sequence` (see ReadProbe) if the transport has one. Thread-safe; must not
  /// call into the hub synchronously.
  virtual void send_read_check(uint64_t sequence) { (void)sequence; }
  /// The transport starts its own read checks as it writes (the check rides in a data write): the
  /// sweep starts one only for a connection that wrote nothing for a while after it fell due.
  virtual bool checks_as_it_writes() const { return false; }

  /// Read confirmation: enabled by transports (or a Join) that can ask the peer to confirm.
  ReadProbe& read_probe() { return read_probe_; }

  /// After each completed write: progress for stall detection, counters, latency.
  void written(const Encoded& message, Metrics& metrics);

  /// The publisher's stream counters (null before it joins with an avatar).
  std::shared_ptr<StreamCounters> stream_counters();
  /// The client's Join asked for batches (ServerMessage.batch): the transport may coalesce.
  bool accepts_batches() const { return accepts_batches_.load(std::memory_order_relaxed); }
  /// The transport holds its writes for a peer that reads slower than its frames come: its
  /// frames are left to latest-wins (no older frame kept for a window).
  bool holding_writes() const { return holding_writes_.load(std::memory_order_relaxed); }

  /// Where the state lies that a wake and its write touch (see HotRanges).
  const HotRanges& hot() const { return hot_; }

 protected:
  /// The transport's own hot state (ranges 2 and 3). Before the connection opens.
  void set_hot(size_t index, const void* begin, size_t bytes) { hot_[index] = HotRange{begin, bytes}; }
  void set_holding_writes(bool on) { holding_writes_.store(on, std::memory_order_relaxed); }
  /// Set once, by the transport, before the connection is opened to the hub.
  void set_wake_group(std::shared_ptr<WakeGroup> group) { wake_group_ = std::move(group); }

 private:
  friend class Hub;
  const std::string transport_;
  const std::string peer_;
  const std::optional<TokenClaims> claims_;
  const uint64_t id_;
  Outbox outbox_;
  std::atomic<bool> accepts_batches_{false};
  std::atomic<bool> holding_writes_{false};
  ReadProbe read_probe_;
  std::shared_ptr<WakeGroup> wake_group_;
  HotRanges hot_{};

  // Hub state, guarded by mu_.
  std::mutex mu_;
  bool joined_ = false;
  bool closed_ = false;
  std::string room_;
  uint32_t participant_id_ = 0;
  uint32_t stream_id_ = 0;
  uint64_t last_sequence_ = 0;
  std::shared_ptr<StreamCounters> counters_;  // this participant's stream
  double tokens_;
  Clock::time_point refill_at_;
  Clock::time_point last_rate_error_{};
  uint64_t rate_limited_ = 0;
  std::optional<Clock::time_point> unread_since_;  // first time the peer's unread bytes passed the bound
};

// Lock order (never taken the other way round): rooms_mu_ → Room::mu → Connection::mu_ →
// Outbox's own lock; connections_mu_ is taken alone; recordings_mu_ alone or after rooms_mu_,
// and a RecordingWriter's own lock after Room::mu; a WakeGroup's lock after Room::mu (the fan-out
// queues wakes under it) and alone on the group's thread. Bus calls made under Room::mu
// (watch_frames) only take the bus's own lock, which is never held while the bus calls into the
// hub; calls that wait on other nodes (watch_room) are made with no lock held and answer through
// a callback, so no I/O thread ever waits on the bus.
class Hub final : public BusSink {
 public:
  Hub(const AvatarStore& avatars, Bus& bus, Metrics& metrics, HubLimits limits);
  ~Hub() override;
  Hub(const Hub&) = delete;
  Hub& operator=(const Hub&) = delete;

  void on_open(const std::shared_ptr<Connection>& connection);
  /// Untrusted bytes of one message (a WebSocket frame): rate, size cap, parse, checks, dispatch.
  Handled on_bytes(const std::shared_ptr<Connection>& connection, std::span<const std::byte> bytes);
  /// A message already parsed by the transport (gRPC); `wire_bytes` is its encoded size. The
  /// same rate, size and content checks as on_bytes.
  Handled on_message(const std::shared_ptr<Connection>& connection, const proto::ClientMessage& message, size_t wire_bytes);
  /// A transport-level control frame (a WebSocket ping): charged to the connection's message
  /// rate. False when over it: the frame cannot be refused, so the connection is disconnected.
  bool on_control_frame(const std::shared_ptr<Connection>& connection);
  /// The transport is gone: leave the room (others are told), forget the connection.
  void on_close(const std::shared_ptr<Connection>& connection, std::string_view why);

  /// Sends every connection a Disconnect(SHUTTING_DOWN); transports close after writing it.
  void shutdown(std::string_view message);
  /// Disconnects connections whose write has been stuck past the slow timeout, or whose peer has
  /// not confirmed reading for that long, and sends read checks that are due. Call periodically
  /// (every 100 ms: the cut comes within slow_timeout plus that).
  void sweep();
  /// A transport measured that its peer leaves `unread` bytes unread (sent, not taken off its
  /// socket) at `now`; past max_unread_bytes for slow_timeout the connection is a slow consumer.
  void on_unread_bytes(const std::shared_ptr<Connection>& connection, size_t unread, Clock::time_point now);
  /// The transport closed a connection that showed no sign of life within its idle timeout.
  void on_idle_timeout(const std::shared_ptr<Connection>& connection);
  /// Tells every connection that the avatar list changed (after an AvatarStore reload).
  void announce_avatars(const proto::AvatarList& avatars);

  /// Starts recording `room` (it need not exist yet: it is recorded from when it does). A room
  /// already being recorded answers with that recording. `by` is who asked, for the log.
  core::Result<proto::RecordingInfo> start_recording(const std::string& room, const std::string& by);
  /// Ends the room's recording (the end record is written and synced before this returns).
  core::Result<proto::RecordingInfo> stop_recording(const std::string& room, const std::string& by);
  /// Ends every recording (shutdown).
  void stop_all_recordings(const std::string& reason);
  /// The recordings on disk, newest first, the active ones with their live counts; at most `limit`.
  std::vector<proto::RecordingInfo> list_recordings(size_t limit = 1000);
  /// The file of recording `id`, when it exists and the id is well-formed.
  std::optional<std::filesystem::path> recording_path(const std::string& id) const;
  void configure_recordings(RecordingConfig config);

  size_t connection_count() const;
  int64_t room_count() const;
  int64_t participant_count() const;
  const HubLimits& limits() const { return limits_; }
  /// How often a connection's reads are checked (ReadProbe): a quarter of the slow timeout.
  Clock::duration read_check_interval() const;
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
    AvatarRef avatar;  // pins the published model while the participant is here
    bool subscribe = true;
    bool announced = false;  // on the roster: in Welcomes and room snapshots, its join and leave sent
  };
  struct RemoteMember {
    proto::Participant info;
    std::string node;
  };
  struct Room {
    std::mutex mu;
    // A room new to this node waits for the other nodes' state before anyone is admitted;
    // joins meanwhile wait in `pending`, and events that arrive meanwhile are applied at once.
    bool syncing = false;
    std::vector<Member> pending;
    std::set<uint32_t> left_while_syncing;         // remote participants gone before the snapshot came
    std::map<uint32_t, Member> members;            // by participant id: this node's
    // The members that subscribe, flat, for the fan-out's loop (in no order): kept with `members`.
    struct Viewer {
      std::shared_ptr<Connection> connection;
      uint32_t stream_id;  // its own stream (0: none), which it is not sent
      HotRanges hot;       // connection->hot(), here so that prefetching it reads no connection
    };
    std::vector<Viewer> fanout;
    std::map<uint32_t, RemoteMember> remote;       // by participant id: on other nodes
    std::map<uint32_t, SharedMessage> latest;      // by stream id: the last frame
    std::map<uint32_t, PoseStreamEncoder> coders;  // by stream id: fixed-point forms for delta viewers
    size_t viewers = 0;                            // members that subscribe, and a recorder
    size_t announced_watchers = 0;                 // members on the roster that publish nothing
    std::shared_ptr<RecordingWriter> recorder;     // while the room is recorded
  };
  struct ActiveRecording {
    std::shared_ptr<RecordingWriter> writer;
    proto::RecordingInfo info;
  };
  // A join admitted under the room's lock, finished (woken, announced) after it is released.
  struct Admission {
    std::shared_ptr<Connection> connection;
    proto::Participant info;
    std::string room;
    Outbox::Push pushed = Outbox::Push::kAppended;
    std::optional<Refusal> refusal;
    bool gone = false;  // the connection closed while it waited
    bool announced = false;
  };

  Handled dispatch(const std::shared_ptr<Connection>& c, const proto::ClientMessage& message);
  Handled handle_join(const std::shared_ptr<Connection>& c, const proto::Join& join);
  Handled handle_frame(const std::shared_ptr<Connection>& c, const proto::PoseFrame& frame);
  void handle_ping(const std::shared_ptr<Connection>& c, const proto::Ping& ping);
  Admission admit_locked(Room& room, const std::string& room_name, Member member);
  void finish_admission(Admission admission);
  void on_room_synced(const std::string& room_name, RemoteRoomState state);
  void leave(const std::shared_ptr<Connection>& c, std::string_view reason);
  void drop_room_if_empty(const std::string& room_name);
  Handled refuse(const std::shared_ptr<Connection>& c, const Refusal& refusal);
  void send_control(const std::shared_ptr<Connection>& c, SharedMessage message);
  void disconnect(const std::shared_ptr<Connection>& c, proto::DisconnectReason reason, const std::string& message,
                  bool abort_now);
  void disconnect_stalled(const std::shared_ptr<Connection>& c);
  bool take_token(Connection& c);
  void attach_recorder_locked(Room& room, const std::string& room_name, const std::shared_ptr<RecordingWriter>& writer);
  proto::RecordingInfo live_info(const ActiveRecording& r) const;
  std::shared_ptr<Room> find_room(const std::string& name) const;
  std::vector<std::shared_ptr<Connection>> all_connections() const;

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

  // Taken alone, or after rooms_mu_ (a room created while its recording is active).
  mutable std::mutex recordings_mu_;
  RecordingConfig recording_config_;
  std::map<std::string, ActiveRecording> recordings_;  // by room
  // Every recording id this process gave out: a new one never repeats one, even when the file of
  // the earlier one (started in the same second) has been deleted since.
  std::set<std::string> recording_ids_;
  struct SummaryCache {
    uint64_t size = 0;
    std::filesystem::file_time_type mtime;
    proto::RecordingInfo info;
  };
  std::map<std::string, SummaryCache> summaries_;  // by id: files read once while unchanged
};

}  // namespace splatcast::server
