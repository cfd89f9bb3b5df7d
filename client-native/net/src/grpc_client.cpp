// The gRPC session client (sync API: one reader thread, writes from the caller) and the Publish call.
#include <grpcpp/grpcpp.h>

#include <atomic>
#include <mutex>
#include <thread>

#include "queue.h"
#include "splatcast/net/client.h"
#include "splatcast/session.grpc.pb.h"

namespace splatcast::net {
namespace {

std::shared_ptr<grpc::Channel> make_channel(const std::string& host, uint16_t port) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  return grpc::CreateCustomChannel(host + ":" + std::to_string(port), grpc::InsecureChannelCredentials(), args);
}

std::string status_text(const grpc::Status& status) {
  return fmt::format("gRPC status {}: {}", static_cast<int>(status.error_code()), status.error_message());
}

class GrpcClient final : public SessionClient {
 public:
  explicit GrpcClient(const SessionOptions& options) : queue_(options.max_queued) {}
  ~GrpcClient() override {
    close();
    if (reader_.joinable()) reader_.join();
  }

  core::Status connect(const std::string& host, uint16_t port, const SessionOptions& options) {
    auto channel = make_channel(host, port);
    if (!channel->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(10))) {
      return core::make_error("grpc {}:{}: cannot connect", host, port);
    }
    stub_ = proto::Splatcast::NewStub(channel);
    if (!options.token.empty()) context_.AddMetadata("authorization", "Bearer " + options.token);
    stream_ = stub_->Session(&context_);
    reader_ = std::thread([this] { read_loop(); });
    return core::ok_status();
  }

  core::Status send(const proto::ClientMessage& message) override {
    std::lock_guard lock(write_mu_);
    if (half_closed_ || queue_.closed()) return core::make_error("grpc: closed ({})", queue_.reason());
    bool written;
    if (message.has_join() && !message.join().answers_read_checks()) {
      // This client answers read checks as it reads them (read_loop): the server can then tell
      // by time, at any frame rate, when it stops reading.
      proto::ClientMessage join = message;
      join.mutable_join()->set_answers_read_checks(true);
      written = stream_->Write(join);
    } else {
      written = stream_->Write(message);
    }
    if (!written) return core::make_error("grpc: the server ended the call");
    return core::ok_status();
  }

  core::Status send_raw(std::string, bool) override { return core::make_error("grpc: raw bytes cannot be sent on a typed stream"); }

  std::optional<proto::ServerMessage> receive(std::chrono::milliseconds timeout, int64_t* arrival_us) override {
    return queue_.pop(timeout, arrival_us);
  }

  void set_reading(bool reading) override {
    {
      std::lock_guard lock(read_mu_);
      reading_ = reading;
    }
    read_cv_.notify_all();
  }

  bool closed() const override { return queue_.closed(); }
  std::string close_reason() const override { return queue_.reason(); }
  uint64_t bytes_received() const override { return bytes_received_.load(); }

  void close() override {
    if (closing_.exchange(true)) return;
    if (stream_) {
      std::lock_guard lock(write_mu_);
      half_closed_ = true;
      context_.TryCancel();
    }
    set_reading(true);
  }

 private:
  void read_loop() {
    proto::ServerMessage m;
    for (;;) {
      {
        std::unique_lock lock(read_mu_);
        read_cv_.wait(lock, [&] { return reading_; });
      }
      if (!stream_->Read(&m)) break;
      bytes_received_ += m.ByteSizeLong();
      if (m.has_read_check()) {  // answered here, as it is read; not handed to the caller
        proto::ClientMessage answer;
        answer.mutable_read_check_answer()->set_sequence(m.read_check().sequence());
        std::lock_guard lock(write_mu_);
        if (!half_closed_) stream_->Write(answer);
        continue;
      }
      queue_.push(m);
    }
    const grpc::Status status = stream_->Finish();
    queue_.close(closing_ ? "closed by this client" : status_text(status));
  }

  std::unique_ptr<proto::Splatcast::Stub> stub_;
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<proto::ClientMessage, proto::ServerMessage>> stream_;
  MessageQueue queue_;
  std::thread reader_;
  std::mutex write_mu_, read_mu_;
  std::condition_variable read_cv_;
  bool reading_ = true, half_closed_ = false;
  std::atomic<bool> closing_{false};
  std::atomic<uint64_t> bytes_received_{0};
};

class GrpcPublisherImpl final : public GrpcPublisher {
 public:
  core::Status open(const std::string& host, uint16_t port, const std::string& token, const proto::Join& join) {
    auto channel = make_channel(host, port);
    if (!channel->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(10))) {
      return core::make_error("grpc {}:{}: cannot connect", host, port);
    }
    stub_ = proto::Splatcast::NewStub(channel);
    if (!token.empty()) context_.AddMetadata("authorization", "Bearer " + token);
    writer_ = stub_->Publish(&context_, &summary_);
    proto::PublishRequest first;
    *first.mutable_join() = join;
    if (!writer_->Write(first)) return core::make_error("grpc publish: the server ended the call at join");
    return core::ok_status();
  }
  bool write(const proto::PoseFrame& frame) override {
    proto::PublishRequest request;
    *request.mutable_frame() = frame;
    return writer_->Write(request);
  }
  core::Result<proto::PublishSummary> finish() override {
    writer_->WritesDone();
    const grpc::Status status = writer_->Finish();
    if (!status.ok()) return core::make_error("grpc publish: {}", status_text(status));
    return summary_;
  }

 private:
  std::unique_ptr<proto::Splatcast::Stub> stub_;
  grpc::ClientContext context_;
  proto::PublishSummary summary_;
  std::unique_ptr<grpc::ClientWriter<proto::PublishRequest>> writer_;
};

}  // namespace

core::Result<std::unique_ptr<SessionClient>> connect_grpc(const std::string& host, uint16_t port, const SessionOptions& options) {
  auto client = std::make_unique<GrpcClient>(options);
  if (auto s = client->connect(host, port, options); !s) return s.error();
  return std::unique_ptr<SessionClient>(std::move(client));
}

core::Result<proto::AvatarList> list_avatars_grpc(const std::string& host, uint16_t port, const std::string& token) {
  auto stub = proto::Splatcast::NewStub(make_channel(host, port));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);
  proto::AvatarList list;
  const grpc::Status status = stub->ListAvatars(&context, proto::ListAvatarsRequest(), &list);
  if (!status.ok()) return core::make_error("ListAvatars: {}", status_text(status));
  return list;
}

core::Result<std::unique_ptr<GrpcPublisher>> GrpcPublisher::open(const std::string& host, uint16_t port,
                                                                 const std::string& token, const proto::Join& join) {
  auto p = std::make_unique<GrpcPublisherImpl>();
  if (auto s = p->open(host, port, token, join); !s) return s.error();
  return std::unique_ptr<GrpcPublisher>(std::move(p));
}

}  // namespace splatcast::net
