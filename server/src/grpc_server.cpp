// gRPC callback-API reactors over the room hub.
#include "splatcast/server/grpc_server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <spdlog/spdlog.h>

#include <mutex>

#include "splatcast/server/local_connection.h"
#include "splatcast/session.grpc.pb.h"

namespace splatcast::server {
namespace {

constexpr char kServiceName[] = "splatcast.proto.Splatcast";

// The token of a call, or the status that refuses it.
struct CallAuth {
  std::optional<TokenClaims> claims;
  std::optional<grpc::Status> refusal;
};

CallAuth authenticate(grpc::CallbackServerContext* context, const std::optional<std::string>& secret, Metrics& metrics) {
  CallAuth auth;
  if (!secret) return auth;
  const auto& md = context->client_metadata();
  auto it = md.find("authorization");
  std::string token;
  if (it != md.end()) {
    const std::string_view value(it->second.data(), it->second.size());
    token = std::string(bearer_token(value));
  }
  const auto now = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch());
  auto verified = verify_token(token, *secret, now.count());
  if (!verified) {
    metrics.auth_refusals.fetch_add(1);
    spdlog::warn("grpc {}: refused: {}", context->peer(), verified.message());
    auth.refusal = grpc::Status(grpc::StatusCode::UNAUTHENTICATED, verified.message());
    return auth;
  }
  auth.claims = std::move(verified).value();
  return auth;
}

template <class Base>
class Refused final : public Base {
 public:
  explicit Refused(const grpc::Status& status) { this->Finish(status); }
  void OnDone() override { delete this; }
};

// ---------------------------------------------------------------------------------------------
// Session: a bidirectional stream of the hub's envelopes.

class SessionReactor;

class GrpcConnection final : public Connection {
 public:
  GrpcConnection(std::string peer, std::optional<TokenClaims> claims, const HubLimits& limits, Metrics& metrics)
      : Connection("grpc", std::move(peer), std::move(claims), limits), metrics_(metrics) {}
  void attach(SessionReactor* reactor) {
    std::lock_guard lock(mu_);
    reactor_ = reactor;
  }
  void wake() override;
  void abort() override;
  // A ServerMessage.read_check, queued behind what is due (clients that asked for them, by Join).
  void send_read_check(uint64_t sequence) override {
    proto::ServerMessage m;
    m.mutable_read_check()->set_sequence(sequence);
    if (outbox().push_control(encode(std::move(m))) == Outbox::Push::kOverflow) {
      read_probe().withdraw(sequence);
      return;
    }
    metrics_.read_checks.fetch_add(1, std::memory_order_relaxed);
    wake();
  }

 private:
  Metrics& metrics_;
  std::mutex mu_;
  SessionReactor* reactor_ = nullptr;
};

class SessionReactor final : public grpc::ServerBidiReactor<proto::ClientMessage, proto::ServerMessage> {
 public:
  SessionReactor(Hub& hub, grpc::CallbackServerContext* context, std::optional<TokenClaims> claims)
      : hub_(hub), context_(context) {
    connection_ = std::make_shared<GrpcConnection>(context->peer(), std::move(claims), hub.limits(), hub.metrics());
    connection_->attach(this);
    hub_.metrics().grpc_connections.fetch_add(1);
    hub_.on_open(connection_);
    spdlog::debug("grpc {}: session opened", connection_->peer());
    StartRead(&in_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      // The client half-closed (or the call broke): end the call once pending writes are out.
      finish(grpc::Status::OK);
      return;
    }
    hub_.on_message(connection_, in_, in_.ByteSizeLong());
    in_.Clear();
    StartRead(&in_);
  }

  void pump() {
    SharedMessage next;
    {
      std::lock_guard lock(mu_);
      if (writing_ || finish_called_) return;
      if (cancelled_) {  // nothing more can be written: end the call now
        if (finish_pending_) finish_locked();
        return;
      }
      next = connection_->outbox().pop(Clock::now());
      if (!next) {
        if (finish_pending_) finish_locked();
        return;
      }
      writing_ = true;
      current_ = next;
    }
    connection_->read_probe().on_write(Clock::now());
    StartWrite(&next->message);
  }

  void OnWriteDone(bool ok) override {
    SharedMessage done;
    {
      std::lock_guard lock(mu_);
      writing_ = false;
      done = std::move(current_);
      if (!ok) {
        // The call is broken or cancelled: no write will succeed, so the call ends now, with the
        // status asked for before (a cancel that came while this write was in flight) or this one.
        connection_->outbox().completed();
        if (!finish_pending_) status_ = grpc::Status(grpc::StatusCode::UNAVAILABLE, "write failed");
        finish_pending_ = true;
        finish_locked();
        return;
      }
    }
    connection_->written(*done, hub_.metrics());
    if (done->message.has_disconnect()) {
      const auto& d = done->message.disconnect();
      finish(grpc::Status(d.reason() == proto::DISCONNECT_SHUTTING_DOWN ? grpc::StatusCode::UNAVAILABLE
                                                                         : grpc::StatusCode::RESOURCE_EXHAUSTED,
                          d.message()));
      return;
    }
    pump();
  }

  void cancel() { context_->TryCancel(); }

  // The client cancelled, its deadline passed or the server is shutting down: whatever is being
  // written fails (OnWriteDone(false) ends the call), else the call ends here.
  void OnCancel() override {
    {
      std::lock_guard lock(mu_);
      cancelled_ = true;
    }
    finish(grpc::Status::CANCELLED);
  }

  void OnDone() override {
    connection_->attach(nullptr);
    hub_.metrics().grpc_connections.fetch_sub(1);
    hub_.on_close(connection_, "session ended");
    spdlog::debug("grpc {}: session closed", connection_->peer());
    delete this;
  }

 private:
  // Finish may not overlap a write: it waits for the one in flight.
  void finish(grpc::Status status) {
    std::lock_guard lock(mu_);
    if (finish_called_ || finish_pending_) return;
    status_ = std::move(status);
    finish_pending_ = true;
    if (!writing_) finish_locked();
  }
  void finish_locked() {
    if (finish_called_) return;
    finish_called_ = true;
    Finish(status_);
  }

  Hub& hub_;
  grpc::CallbackServerContext* context_;
  std::shared_ptr<GrpcConnection> connection_;
  proto::ClientMessage in_;
  std::mutex mu_;
  SharedMessage current_;
  bool writing_ = false, cancelled_ = false, finish_pending_ = false, finish_called_ = false;
  grpc::Status status_;
};

void GrpcConnection::wake() {
  std::lock_guard lock(mu_);
  if (reactor_) reactor_->pump();
}

void GrpcConnection::abort() {
  std::lock_guard lock(mu_);
  if (reactor_) reactor_->cancel();
}

// ---------------------------------------------------------------------------------------------
// Publish: a client stream of frames after one join; what the hub answers is summarised.

// The gRPC status for a hub refusal of a Publish call's join.
grpc::StatusCode status_of(proto::ErrorCode code) {
  switch (code) {
    case proto::ERROR_PERMISSION_DENIED: return grpc::StatusCode::PERMISSION_DENIED;
    case proto::ERROR_UNKNOWN_ROOM:
    case proto::ERROR_UNKNOWN_AVATAR: return grpc::StatusCode::NOT_FOUND;
    case proto::ERROR_ROOM_FULL:
    case proto::ERROR_RATE_LIMITED: return grpc::StatusCode::RESOURCE_EXHAUSTED;
    case proto::ERROR_ALREADY_JOINED: return grpc::StatusCode::FAILED_PRECONDITION;
    case proto::ERROR_UNSPECIFIED: return grpc::StatusCode::UNAVAILABLE;  // a Disconnect
    default: return grpc::StatusCode::INVALID_ARGUMENT;  // the join itself is malformed
  }
}

class PublishReactor final : public grpc::ServerReadReactor<proto::PublishRequest> {
 public:
  PublishReactor(Hub& hub, grpc::CallbackServerContext* context, std::optional<TokenClaims> claims,
                 proto::PublishSummary* summary)
      : hub_(hub), summary_(summary) {
    // Nothing goes back on a client stream until the end: the hub's answers are read locally.
    connection_ = std::make_shared<LocalConnection>("grpc-publish", context->peer(), std::move(claims), hub.limits(),
                                                    hub.metrics());
    hub_.metrics().grpc_connections.fetch_add(1);
    hub_.on_open(connection_);
    guard_->self = this;
    StartRead(&in_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      end(grpc::Status::OK);
      return;
    }
    if (state_ == State::kAwaitJoin) {
      if (!in_.has_join() || in_.join().avatar_id().empty()) {
        end(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "Publish: the first message must be a join with an avatar_id"));
        return;
      }
      proto::ClientMessage m;
      *m.mutable_join() = in_.join();
      m.mutable_join()->set_no_subscribe(true);
      state_ = State::kJoining;
      // The Welcome may come later (a room new to this node waits for the others'): the next
      // read starts once the hub has answered.
      connection_->set_on_answer([guard = guard_] {
        std::lock_guard lock(guard->mu);
        if (guard->self) guard->self->on_answer();
      });
      hub_.on_message(connection_, m, in_.ByteSizeLong());
      on_answer();
      return;
    }
    if (in_.has_frame()) {
      proto::ClientMessage m;
      *m.mutable_frame() = in_.frame();
      switch (hub_.on_message(connection_, m, in_.ByteSizeLong())) {
        case Handled::kAccepted: ++accepted_; break;
        case Handled::kRefused: ++rejected_; break;
        case Handled::kRateLimited: ++rate_limited_; break;
      }
    } else {
      ++rejected_;  // a second join
    }
    if (connection_->disconnected()) {
      end(grpc::Status(grpc::StatusCode::UNAVAILABLE, connection_->last_error()));
      return;
    }
    in_.Clear();
    StartRead(&in_);
  }

  // A call cancelled while its join waits for the hub has no read in flight to fail: it ends here.
  void OnCancel() override {
    bool joining = false;
    {
      std::lock_guard lock(mu_);
      joining = state_ == State::kJoining;
    }
    if (joining) end(grpc::Status::CANCELLED);
  }

  void OnDone() override {
    connection_->set_on_answer(nullptr);
    {
      std::lock_guard lock(guard_->mu);  // waits for an answer being handled on another thread
      guard_->self = nullptr;
    }
    hub_.metrics().grpc_connections.fetch_sub(1);
    hub_.on_close(connection_, "publish ended");
    delete this;
  }

 private:
  enum class State { kAwaitJoin, kJoining, kJoined };

  // The hub queued an answer: while joining, a Welcome starts the frames, an Error ends the call.
  void on_answer() {
    {
      std::lock_guard lock(mu_);
      if (state_ != State::kJoining || ended_) return;
      if (connection_->welcomed()) {
        state_ = State::kJoined;
      } else if (connection_->errors() > 0 || connection_->disconnected()) {
        state_ = State::kJoined;  // ended below
        refused_ = true;
      } else {
        return;  // not answered yet
      }
    }
    if (refused_) {
      end(grpc::Status(status_of(connection_->last_error_code()), "Publish: join refused: " + connection_->last_error()));
      return;
    }
    in_.Clear();
    StartRead(&in_);
  }

  void end(const grpc::Status& status) {
    {
      std::lock_guard lock(mu_);
      if (ended_) return;
      ended_ = true;
    }
    summary_->set_frames_accepted(accepted_);
    summary_->set_frames_rejected(rejected_);
    summary_->set_frames_rate_limited(rate_limited_);
    if (auto counters = connection_->stream_counters()) {
      summary_->set_viewer_frames_delivered(counters->delivered.load());
      summary_->set_viewer_frames_superseded(counters->superseded.load());
    }
    summary_->set_last_error(connection_->last_error());
    summary_->set_stream_id(connection_->stream_id());
    Finish(status);
  }

  // The hub may answer on another thread after the call ended: the callback reaches the reactor
  // only while it lives (recursive: an answer handled inline may end the call).
  struct Guard {
    std::recursive_mutex mu;
    PublishReactor* self = nullptr;
  };
  std::shared_ptr<Guard> guard_ = std::make_shared<Guard>();
  Hub& hub_;
  proto::PublishSummary* summary_;
  std::shared_ptr<LocalConnection> connection_;
  proto::PublishRequest in_;
  std::mutex mu_;
  State state_ = State::kAwaitJoin;
  bool ended_ = false, refused_ = false;
  uint64_t accepted_ = 0, rejected_ = 0, rate_limited_ = 0;
};

class Service final : public proto::Splatcast::CallbackService {
 public:
  Service(Hub& hub, std::optional<std::string> secret, std::atomic<bool>& draining)
      : hub_(hub), secret_(std::move(secret)), draining_(draining) {}

  grpc::ServerBidiReactor<proto::ClientMessage, proto::ServerMessage>* Session(grpc::CallbackServerContext* context) override {
    using Base = grpc::ServerBidiReactor<proto::ClientMessage, proto::ServerMessage>;
    if (draining_) return new Refused<Base>(grpc::Status(grpc::StatusCode::UNAVAILABLE, "the server is shutting down"));
    auto auth = authenticate(context, secret_, hub_.metrics());
    if (auth.refusal) return new Refused<Base>(*auth.refusal);
    return new SessionReactor(hub_, context, std::move(auth.claims));
  }

  grpc::ServerReadReactor<proto::PublishRequest>* Publish(grpc::CallbackServerContext* context,
                                                          proto::PublishSummary* summary) override {
    using Base = grpc::ServerReadReactor<proto::PublishRequest>;
    if (draining_) return new Refused<Base>(grpc::Status(grpc::StatusCode::UNAVAILABLE, "the server is shutting down"));
    auto auth = authenticate(context, secret_, hub_.metrics());
    if (auth.refusal) return new Refused<Base>(*auth.refusal);
    return new PublishReactor(hub_, context, std::move(auth.claims), summary);
  }

  grpc::ServerUnaryReactor* ListAvatars(grpc::CallbackServerContext* context, const proto::ListAvatarsRequest*,
                                        proto::AvatarList* response) override {
    // In token mode the list needs a token, as GET /v1/avatars does (docs/decisions.md).
    auto* reactor = context->DefaultReactor();
    auto auth = authenticate(context, secret_, hub_.metrics());
    if (auth.refusal) {
      reactor->Finish(*auth.refusal);
      return reactor;
    }
    *response = hub_.avatars().list();
    reactor->Finish(grpc::Status::OK);
    return reactor;
  }

  grpc::ServerUnaryReactor* Record(grpc::CallbackServerContext* context, const proto::RecordRequest* request,
                                   proto::RecordingInfo* response) override {
    auto* reactor = context->DefaultReactor();
    auto auth = authenticate(context, secret_, hub_.metrics());
    if (auth.refusal) {
      reactor->Finish(*auth.refusal);
      return reactor;
    }
    if (auth.claims && !(auth.claims->grants & kGrantRecord)) {
      hub_.metrics().auth_refusals.fetch_add(1);
      reactor->Finish(grpc::Status(grpc::StatusCode::PERMISSION_DENIED, "the token has no record grant"));
      return reactor;
    }
    if (auth.claims && !auth.claims->allows_room(request->room())) {
      hub_.metrics().auth_refusals.fetch_add(1);
      reactor->Finish(grpc::Status(grpc::StatusCode::PERMISSION_DENIED,
                                   fmt::format("the token is for room '{}', not '{}'", auth.claims->room, request->room())));
      return reactor;
    }
    if (auto refusal = check_room_name(request->room())) {
      reactor->Finish(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, refusal->message));
      return reactor;
    }
    const std::string by = auth.claims ? auth.claims->identity : "grpc " + context->peer();
    auto result = request->stop() ? hub_.stop_recording(request->room(), by) : hub_.start_recording(request->room(), by);
    if (!result) {
      reactor->Finish(grpc::Status(request->stop() ? grpc::StatusCode::NOT_FOUND : grpc::StatusCode::FAILED_PRECONDITION, result.message()));
      return reactor;
    }
    *response = *result;
    reactor->Finish(grpc::Status::OK);
    return reactor;
  }

 private:
  Hub& hub_;
  std::optional<std::string> secret_;
  std::atomic<bool>& draining_;
};

}  // namespace

struct GrpcServer::Impl {
  std::atomic<bool> draining{false};
  std::unique_ptr<Service> service;
  std::unique_ptr<grpc::Server> server;
  int port = 0;
};

core::Result<std::unique_ptr<GrpcServer>> GrpcServer::start(Hub& hub, GrpcOptions options) {
  auto impl = std::make_unique<Impl>();
  impl->service = std::make_unique<Service>(hub, options.secret, impl->draining);
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.address, grpc::InsecureServerCredentials(), &impl->port);
  builder.RegisterService(impl->service.get());
  builder.SetMaxReceiveMessageSize(static_cast<int>(options.max_receive_bytes));
  builder.SetMaxSendMessageSize(64 * 1024 * 1024);
  impl->server = builder.BuildAndStart();
  if (!impl->server || impl->port == 0) return core::make_error("grpc: cannot listen on {}", options.address);
  if (auto* health = impl->server->GetHealthCheckService()) {
    health->SetServingStatus(kServiceName, true);
    health->SetServingStatus("", true);
  }
  return std::unique_ptr<GrpcServer>(new GrpcServer(std::move(impl)));
}

GrpcServer::GrpcServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GrpcServer::~GrpcServer() {
  if (impl_->server) impl_->server->Shutdown(std::chrono::system_clock::now());
}
int GrpcServer::port() const { return impl_->port; }

void GrpcServer::shutdown(std::chrono::milliseconds deadline) {
  impl_->draining = true;
  if (auto* health = impl_->server->GetHealthCheckService()) {
    health->SetServingStatus(kServiceName, false);
    health->SetServingStatus("", false);
  }
  impl_->server->Shutdown(std::chrono::system_clock::now() + deadline);
}

}  // namespace splatcast::server
