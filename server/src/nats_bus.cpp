// The NATS bus: cnats connection, per-room subscriptions, sync requests, node heartbeats.
#include "splatcast/server/nats_bus.h"

#include <nats/nats.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <list>
#include <utility>
#include <vector>
#include <random>

namespace splatcast::server {
namespace {

constexpr char kHeartbeatSubject[] = "splatcast.nodes.heartbeat";

std::string subject(const std::string& room, const char* kind) { return "splatcast.room." + room + "." + kind; }

std::string nats_error(natsStatus s) { return natsStatus_GetText(s); }

}  // namespace

struct NatsBus::Impl {
  natsConnection* connection = nullptr;
  // One subscription's context: alive until the bus goes (a callback may still be running when
  // a subscription is dropped).
  struct Subscription {
    NatsBus* bus = nullptr;
    std::string room;
    natsSubscription* sub = nullptr;
  };
  std::mutex mu;
  std::map<std::string, std::unique_ptr<Subscription>> events, sync, frames;  // by room
  // Dropped subscriptions, freed a while later: a callback may still be running on one.
  std::list<std::pair<Clock::time_point, std::unique_ptr<Subscription>>> retired;
  Subscription heartbeat_sub;
  std::map<std::string, Clock::time_point> nodes;  // last heard, by node id

  // Room syncs in flight: the replies collected so far, handed to the hub at the deadline.
  struct PendingSync {
    NatsBus* bus = nullptr;
    std::string room;
    Bus::RoomSynced synced;
    Clock::time_point deadline;
    natsInbox* inbox = nullptr;
    natsSubscription* replies = nullptr;
    std::mutex mu;
    RemoteRoomState state;
    ~PendingSync() {
      if (replies) natsSubscription_Destroy(replies);
      if (inbox) natsInbox_Destroy(inbox);
    }
  };
  std::mutex sync_mu;
  std::condition_variable sync_cv;
  bool sync_stop = false;
  std::list<std::shared_ptr<PendingSync>> pending_syncs;
  std::list<std::pair<Clock::time_point, std::shared_ptr<PendingSync>>> retired_syncs;  // under mu

  Subscription* make(std::map<std::string, std::unique_ptr<Subscription>>& map, NatsBus* bus, const std::string& room) {
    auto sub = std::make_unique<Subscription>();
    sub->bus = bus;
    sub->room = room;
    return (map[room] = std::move(sub)).get();
  }
  void drop(std::map<std::string, std::unique_ptr<Subscription>>& map, const std::string& room) {
    auto it = map.find(room);
    if (it == map.end()) return;
    if (it->second->sub) natsSubscription_Unsubscribe(it->second->sub);
    retired.emplace_back(Clock::now(), std::move(it->second));
    map.erase(it);
  }
  void free_retired(Clock::time_point before) {
    while (!retired.empty() && retired.front().first < before) {
      if (retired.front().second->sub) natsSubscription_Destroy(retired.front().second->sub);
      retired.pop_front();
    }
    while (!retired_syncs.empty() && retired_syncs.front().first < before) retired_syncs.pop_front();
  }
};

namespace {

void heard_from(NatsBus::Impl& impl, const std::string& node) {
  std::lock_guard lock(impl.mu);
  impl.nodes[node] = Clock::now();
}

}  // namespace

NatsBus::NatsBus(NatsOptions options, Metrics& metrics)
    : options_(std::move(options)), metrics_(metrics), impl_(std::make_unique<Impl>()) {}

core::Result<std::unique_ptr<NatsBus>> NatsBus::connect(NatsOptions options, Metrics& metrics) {
  if (options.node_id.empty()) {
    char host[256] = {};
    gethostname(host, sizeof(host) - 1);
    std::random_device rd;
    options.node_id = fmt::format("{}-{}-{:04x}", host, getpid(), rd() & 0xffff);
  }
  // One URL, or a cluster's servers in the order to try them (this node's own first): the list
  // is not shuffled, so each node stays on its own server while it answers.
  std::vector<std::string> urls;
  for (size_t at = 0; at <= options.url.size();) {
    const size_t comma = std::min(options.url.find(',', at), options.url.size());
    if (comma > at) urls.push_back(options.url.substr(at, comma - at));
    at = comma + 1;
  }
  if (urls.empty()) return core::make_error("nats: no server URL given");
  std::vector<const char*> url_ptrs;
  for (const auto& u : urls) url_ptrs.push_back(u.c_str());
  auto bus = std::unique_ptr<NatsBus>(new NatsBus(options, metrics));
  natsOptions* opts = nullptr;
  natsStatus s = natsOptions_Create(&opts);
  if (s == NATS_OK) s = natsOptions_SetServers(opts, url_ptrs.data(), static_cast<int>(url_ptrs.size()));
  if (s == NATS_OK) s = natsOptions_SetNoRandomize(opts, true);
  if (s == NATS_OK) {
    s = natsOptions_SetDisconnectedCB(
        opts,
        [](natsConnection* nc, void*) {
          if (natsConnection_IsClosed(nc)) return;  // our own close at shutdown
          spdlog::warn("nats: connection lost; reconnecting (frames to other nodes are held meanwhile)");
        },
        nullptr);
  }
  if (s == NATS_OK) {
    s = natsOptions_SetReconnectedCB(
        opts,
        [](natsConnection* nc, void* closure) {
          char url[256] = {};
          natsConnection_GetConnectedUrl(nc, url, sizeof(url));
          static_cast<Metrics*>(closure)->bus_reconnects.fetch_add(1);
          spdlog::info("nats: reconnected to {}", url);
        },
        &metrics);
  }
  if (s == NATS_OK) s = natsOptions_SetName(opts, ("splatcast-server " + options.node_id).c_str());
  if (s == NATS_OK) s = natsOptions_SetNoEcho(opts, true);
  if (s == NATS_OK) s = natsOptions_SetMaxReconnect(opts, -1);  // a NATS restart is survived
  if (s == NATS_OK) s = natsOptions_SetReconnectWait(opts, 250);
  // Frames go out as they are published, not in batches: batching would hand a node two frames
  // of one stream at once, and latest-wins would drop the first.
  if (s == NATS_OK) s = natsOptions_SetSendAsap(opts, true);
  if (s == NATS_OK) s = natsConnection_Connect(&bus->impl_->connection, opts);
  natsOptions_Destroy(opts);
  if (s != NATS_OK) return core::make_error("nats {}: {}", options.url, nats_error(s));

  auto& hb = bus->impl_->heartbeat_sub;
  hb.bus = bus.get();
  s = natsConnection_Subscribe(
      &hb.sub, bus->impl_->connection, kHeartbeatSubject,
      [](natsConnection*, natsSubscription*, natsMsg* msg, void* closure) {
        auto* ctx = static_cast<Impl::Subscription*>(closure);
        heard_from(*ctx->bus->impl_, std::string(natsMsg_GetData(msg), static_cast<size_t>(natsMsg_GetDataLength(msg))));
        natsMsg_Destroy(msg);
      },
      &hb);
  if (s != NATS_OK) return core::make_error("nats: subscribe {}: {}", kHeartbeatSubject, nats_error(s));
  bus->heartbeat_ = std::thread([b = bus.get()] { b->run_heartbeat(); });
  bus->syncs_ = std::thread([b = bus.get()] { b->run_syncs(); });
  spdlog::info("nats: connected to {} as node {}", options.url, options.node_id);
  return bus;
}

void NatsBus::close() {
  {
    std::lock_guard lock(stop_mu_);
    stop_ = true;
  }
  stop_cv_.notify_all();
  if (heartbeat_.joinable()) heartbeat_.join();
  {
    std::lock_guard lock(impl_->sync_mu);
    impl_->sync_stop = true;
  }
  impl_->sync_cv.notify_all();
  if (syncs_.joinable()) syncs_.join();
  sink_ = nullptr;
  if (impl_->connection && !natsConnection_IsClosed(impl_->connection)) {
    natsConnection_FlushTimeout(impl_->connection, 1000);  // the last leaves reach the others
    natsConnection_Close(impl_->connection);
  }
}

NatsBus::~NatsBus() {
  close();
  if (impl_->connection) {
    if (impl_->heartbeat_sub.sub) natsSubscription_Destroy(impl_->heartbeat_sub.sub);
    for (auto* map : {&impl_->events, &impl_->sync, &impl_->frames}) {
      for (auto& [room, sub] : *map) {
        if (sub->sub) natsSubscription_Destroy(sub->sub);
      }
    }
    impl_->pending_syncs.clear();
    impl_->free_retired(Clock::time_point::max());
    natsConnection_Destroy(impl_->connection);
  }
}

void NatsBus::attach(BusSink* sink) { sink_ = sink; }

void NatsBus::run_heartbeat() {
  for (;;) {
    {
      std::unique_lock lock(stop_mu_);
      if (stop_cv_.wait_for(lock, options_.heartbeat, [&] { return stop_; })) return;
    }
    natsConnection_Publish(impl_->connection, kHeartbeatSubject, options_.node_id.data(),
                           static_cast<int>(options_.node_id.size()));
    std::vector<std::string> lost;
    {
      std::lock_guard lock(impl_->mu);
      const auto now = Clock::now();
      impl_->free_retired(now - std::chrono::seconds(5));
      for (auto it = impl_->nodes.begin(); it != impl_->nodes.end();) {
        if (now - it->second > options_.node_timeout) {
          lost.push_back(it->first);
          it = impl_->nodes.erase(it);
        } else {
          ++it;
        }
      }
    }
    for (const auto& node : lost) {
      spdlog::warn("nats: node {} unheard for {} ms: its participants leave", node, options_.node_timeout.count());
      if (auto* sink = sink_.load()) sink->on_node_lost(node);
    }
  }
}

void NatsBus::watch_room(const std::string& room, RoomSynced synced) {
  Impl& impl = *impl_;
  {
    std::lock_guard lock(impl.mu);
    if (!impl.events.count(room)) {
      auto* ev = impl.make(impl.events, this, room);
      const natsStatus s = natsConnection_Subscribe(
          &ev->sub, impl.connection, subject(room, "events").c_str(),
          [](natsConnection*, natsSubscription*, natsMsg* msg, void* closure) {
            auto* ctx = static_cast<Impl::Subscription*>(closure);
            proto::BusEvent event;
            const int n = natsMsg_GetDataLength(msg);
            if (event.ParseFromArray(natsMsg_GetData(msg), n) && !event.node_id().empty()) {
              heard_from(*ctx->bus->impl_, event.node_id());
              if (auto* sink = ctx->bus->sink_.load()) sink->on_bus_event(ctx->room, encode(event.event()), event.node_id());
            } else {
              spdlog::warn("nats: an event for room '{}' is not a BusEvent; dropped", ctx->room);
            }
            natsMsg_Destroy(msg);
          },
          ev);
      if (s != NATS_OK) spdlog::error("nats: subscribe to {} events: {}", room, nats_error(s));

      auto* sy = impl.make(impl.sync, this, room);
      const natsStatus s2 = natsConnection_Subscribe(
          &sy->sub, impl.connection, subject(room, "sync").c_str(),
          [](natsConnection* nc, natsSubscription*, natsMsg* msg, void* closure) {
            auto* ctx = static_cast<Impl::Subscription*>(closure);
            const char* reply = natsMsg_GetReply(msg);
            auto* sink = ctx->bus->sink_.load();
            if (reply && sink) {
              proto::RoomSnapshot snapshot = sink->room_snapshot(ctx->room);
              if (snapshot.participants_size() > 0) {
                snapshot.set_node_id(ctx->bus->options_.node_id);
                const std::string bytes = snapshot.SerializeAsString();
                natsConnection_Publish(nc, reply, bytes.data(), static_cast<int>(bytes.size()));
              }
            }
            natsMsg_Destroy(msg);
          },
          sy);
      if (s2 != NATS_OK) spdlog::error("nats: subscribe to {} sync: {}", room, nats_error(s2));
    }
  }

  // Ask the other nodes what they hold of the room; every answer within the timeout counts. The
  // answers are collected by the reply subscription's callback and handed over by the sync
  // thread at the deadline, so the caller (an I/O thread) never waits. The events subscription
  // above goes out first on the same connection, so an event after a snapshot is never missed.
  auto pending = std::make_shared<Impl::PendingSync>();
  pending->bus = this;
  pending->room = room;
  pending->synced = std::move(synced);
  pending->deadline = Clock::now() + options_.sync_timeout;
  bool asked = natsInbox_Create(&pending->inbox) == NATS_OK;
  asked = asked && natsConnection_Subscribe(
                       &pending->replies, impl.connection, pending->inbox,
                       [](natsConnection*, natsSubscription*, natsMsg* msg, void* closure) {
                         auto* p = static_cast<Impl::PendingSync*>(closure);
                         proto::RoomSnapshot snapshot;
                         if (snapshot.ParseFromArray(natsMsg_GetData(msg), natsMsg_GetDataLength(msg)) &&
                             !snapshot.node_id().empty()) {
                           heard_from(*p->bus->impl_, snapshot.node_id());
                           std::lock_guard lock(p->mu);
                           for (const auto& part : snapshot.participants()) p->state.participants.emplace_back(part, snapshot.node_id());
                           for (const auto& f : snapshot.latest_frames()) p->state.latest_frames.push_back(f);
                         }
                         natsMsg_Destroy(msg);
                       },
                       pending.get()) == NATS_OK;
  asked = asked && natsConnection_PublishRequest(impl.connection, subject(room, "sync").c_str(), pending->inbox, nullptr, 0) == NATS_OK;
  if (!asked) {
    spdlog::warn("nats: cannot ask the other nodes about room '{}'; it starts empty here", room);
    pending->deadline = Clock::now();
  }
  {
    std::lock_guard lock(impl.sync_mu);
    impl.pending_syncs.push_back(std::move(pending));
  }
  impl.sync_cv.notify_all();
}

void NatsBus::run_syncs() {
  Impl& impl = *impl_;
  std::unique_lock lock(impl.sync_mu);
  for (;;) {
    if (impl.sync_stop) return;
    const auto now = Clock::now();
    std::vector<std::shared_ptr<Impl::PendingSync>> due;
    auto next = Clock::time_point::max();
    for (auto it = impl.pending_syncs.begin(); it != impl.pending_syncs.end();) {
      if ((*it)->deadline <= now) {
        due.push_back(std::move(*it));
        it = impl.pending_syncs.erase(it);
      } else {
        next = std::min(next, (*it)->deadline);
        ++it;
      }
    }
    if (due.empty()) {
      if (next == Clock::time_point::max()) {
        impl.sync_cv.wait(lock);
      } else {
        impl.sync_cv.wait_until(lock, next);
      }
      continue;
    }
    lock.unlock();
    for (auto& p : due) {
      if (p->replies) natsSubscription_Unsubscribe(p->replies);
      RemoteRoomState state;
      {
        std::lock_guard plock(p->mu);
        state = std::move(p->state);
      }
      spdlog::info("nats: watching room '{}' ({} participants on other nodes)", p->room, state.participants.size());
      if (sink_.load()) p->synced(std::move(state));
      std::lock_guard rlock(impl.mu);
      // A reply callback may still be running on this subscription: freed a while later.
      impl.retired_syncs.emplace_back(Clock::now(), std::move(p));
    }
    lock.lock();
  }
}

void NatsBus::unwatch_room(const std::string& room) {
  std::lock_guard lock(impl_->mu);
  impl_->drop(impl_->events, room);
  impl_->drop(impl_->sync, room);
  impl_->drop(impl_->frames, room);
}

void NatsBus::watch_frames(const std::string& room, bool watch) {
  std::lock_guard lock(impl_->mu);
  if (!watch) {
    impl_->drop(impl_->frames, room);
    return;
  }
  if (impl_->frames.count(room)) return;
  auto* fr = impl_->make(impl_->frames, this, room);
  const natsStatus s = natsConnection_Subscribe(
      &fr->sub, impl_->connection, subject(room, "frames").c_str(),
      [](natsConnection*, natsSubscription*, natsMsg* msg, void* closure) {
        auto* ctx = static_cast<Impl::Subscription*>(closure);
        const int n = natsMsg_GetDataLength(msg);
        ctx->bus->metrics_.bus_frames_in.fetch_add(1, std::memory_order_relaxed);
        auto encoded = std::make_shared<Encoded>();
        if (encoded->message.ParseFromArray(natsMsg_GetData(msg), n) && encoded->message.has_frame()) {
          encoded->bytes.assign(natsMsg_GetData(msg), static_cast<size_t>(n));  // fanned out as received
          add_ws_frame(*encoded);
          if (auto* sink = ctx->bus->sink_.load()) sink->on_bus_frame(ctx->room, encoded);
        } else {
          spdlog::warn("nats: a frame for room '{}' is not a frame; dropped", ctx->room);
        }
        natsMsg_Destroy(msg);
      },
      fr);
  if (s != NATS_OK) {
    spdlog::error("nats: subscribe to {} frames: {}", room, nats_error(s));
    return;
  }
  // A slow node drops old frames (counted by NATS as slow-consumer drops) rather than queueing.
  natsSubscription_SetPendingLimits(fr->sub, 1024, 1 << 20);
  // One round trip, so that nats-server has the interest before the first viewer's Welcome goes
  // out: a frame published after the Welcome then reaches this node. Without it the SUB and a
  // publisher's next frame raced (a room new to this node missed that frame). Once per room and
  // node, when its first viewer joins. Not while reconnecting: the round trip would only wait out
  // its timeout on an I/O thread, and the SUB goes out with the reconnect anyway.
  if (natsConnection_Status(impl_->connection) != NATS_CONN_STATUS_CONNECTED) return;
  if (const natsStatus f = natsConnection_FlushTimeout(impl_->connection, 500); f != NATS_OK) {
    spdlog::warn("nats: subscribing to {} frames not confirmed in 500 ms: {}", room, nats_error(f));
  }
}

void NatsBus::publish_frame(const std::string& room, const SharedMessage& frame) {
  if (auto* sink = sink_.load()) sink->on_bus_frame(room, frame);
  const natsStatus s = natsConnection_Publish(impl_->connection, subject(room, "frames").c_str(), frame->bytes.data(),
                                              static_cast<int>(frame->bytes.size()));
  if (s == NATS_OK) {
    metrics_.bus_frames_out.fetch_add(1, std::memory_order_relaxed);
    metrics_.bus_frame_bytes_out.fetch_add(frame->bytes.size(), std::memory_order_relaxed);
  }
}

void NatsBus::publish_event(const std::string& room, const SharedMessage& event) {
  if (auto* sink = sink_.load()) sink->on_bus_event(room, event, {});
  proto::BusEvent wrapped;
  wrapped.set_node_id(options_.node_id);
  *wrapped.mutable_event() = event->message;
  const std::string bytes = wrapped.SerializeAsString();
  const natsStatus s =
      natsConnection_Publish(impl_->connection, subject(room, "events").c_str(), bytes.data(), static_cast<int>(bytes.size()));
  if (s != NATS_OK) {
    spdlog::warn("nats: publishing an event of room '{}': {}", room, nats_error(s));
    return;
  }
  metrics_.bus_events_out.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace splatcast::server
