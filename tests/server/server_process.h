// Starts the real splatcast-server on ephemeral ports for integration tests, and stops it.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/test_support.h"
#include "splatcast/core/file_io.h"
#include "splatcast/core/sha256.h"
#include "splatcast/net/client.h"
#include "splatcast/protocol/protocol.h"

namespace splatcast::test {

/// The content id of the small demo avatar every test server hosts.
inline std::string content_id() { return core::Sha256::hex(small_demo_bytes()); }

/// A valid pose frame numbered `seq` (root at x, one joint turning with the sequence).
inline proto::PoseFrame make_frame(uint64_t seq, float x = 0) {
  core::PoseParams pose{};
  pose[0] = x;
  pose[3 + 5] = 0.001f * static_cast<float>(seq % 500);
  proto::PoseFrame f;
  protocol::encode_pose(pose, f);
  f.set_sequence(seq);
  f.set_capture_time_us(protocol::unix_time_us());
  return f;
}

/// Joins `room` (publishing `avatar` when given): the Welcome or the Error that answered, nullopt
/// when none came within 10 s.
inline std::optional<proto::ServerMessage> join(net::SessionClient& c, const std::string& room, const std::string& avatar = {}) {
  proto::ClientMessage m;
  m.mutable_join()->set_room(room);
  m.mutable_join()->set_avatar_id(avatar);
  if (!c.send(m)) return std::nullopt;
  for (;;) {
    auto r = c.receive(std::chrono::seconds(10));
    if (!r) return std::nullopt;
    if (r->has_welcome() || r->has_error()) return r;
  }
}

/// A sample of a server's /metrics, or -1 when it cannot be read.
inline double metric(uint16_t http_port, const std::string& name) {
  auto res = net::http_request("127.0.0.1", http_port, "GET", "/metrics");
  if (!res) return -1;
  return net::prometheus_value(res->body, name).value_or(-1);
}

/// A program of the build run as a child, its stdout and stderr in a log file.
class ChildProcess {
 public:
  static std::unique_ptr<ChildProcess> start(std::vector<std::string> argv, std::filesystem::path log) {
    auto p = std::unique_ptr<ChildProcess>(new ChildProcess());
    p->log_ = std::move(log);
    p->pid_ = fork();
    if (p->pid_ == 0) {
      const int fd = open(p->log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      std::vector<char*> cargs;
      for (auto& a : argv) cargs.push_back(a.data());
      cargs.push_back(nullptr);
      execv(cargs[0], cargs.data());
      _exit(127);
    }
    return p;
  }

  ~ChildProcess() { kill_now(); }

  /// The exit status once it has exited (128 + signal when killed), else -1; does not wait.
  int poll() {
    if (pid_ <= 0) return exit_status_;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    return exit_status_;
  }

  /// Waits up to `timeout` for it to exit by itself: its status, or -1.
  int wait(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (poll() < 0 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return poll();
  }

  /// SIGTERM, then the exit status (or -1 if it had to be killed after `timeout`).
  int terminate(std::chrono::milliseconds timeout) {
    if (pid_ <= 0) return exit_status_;
    ::kill(pid_, SIGTERM);
    return wait(timeout);
  }

  void signal(int sig) const {
    if (pid_ > 0) ::kill(pid_, sig);
  }

  /// SIGKILL: a process that dies without a word.
  void kill_now() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
    exit_status_ = 128 + SIGKILL;
  }

  std::string log() const {
    std::ifstream in(log_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  /// Whether the log holds `text` within `timeout`: the process writes it asynchronously, after
  /// the test may already have seen what caused it.
  bool log_contains(const std::string& text, std::chrono::milliseconds timeout = std::chrono::seconds(5)) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      if (log().find(text) != std::string::npos) return true;
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

 private:
  ChildProcess() = default;
  std::filesystem::path log_;
  pid_t pid_ = -1;
  int exit_status_ = -1;
};

class ServerProcess {
 public:
  /// The server with the small demo avatar (or `avatar`'s bytes), open mode unless `args` gives --secret-file.
  static std::unique_ptr<ServerProcess> start(const std::string& tag, std::vector<std::string> args,
                                              const std::vector<std::byte>* avatar = nullptr) {
    auto p = std::unique_ptr<ServerProcess>(new ServerProcess());
    p->dir_ = temp_dir("server-" + tag);
    const auto avatars = p->dir_ / "avatars";
    std::filesystem::create_directories(avatars);
    if (auto s = core::write_file_atomic(avatars / "small.sca", avatar ? *avatar : small_demo_bytes(), "test avatar"); !s) return nullptr;
    const auto port_file = p->dir_ / "ports.json";
    std::vector<std::string> argv = {SPLATCAST_SERVER_BIN, "--avatars", avatars.string(), "--http-port", "0",
                                     "--grpc-port",        "0",        "--port-file",     port_file.string(),
                                     "--threads",          "2",        "--web-root",      p->dir_.string(),
                                     "--recordings",       (p->dir_ / "recordings").string(),
                                     "--log-level",        "debug"};
    argv.insert(argv.end(), args.begin(), args.end());
    p->child_ = ChildProcess::start(std::move(argv), p->dir_ / "server.log");
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
      std::ifstream in(port_file);
      if (in) {
        const auto json = nlohmann::json::parse(in, nullptr, false);
        if (json.is_object()) {
          p->http_port = json["http_port"].get<uint16_t>();
          p->grpc_port = json["grpc_port"].get<uint16_t>();
          return p;
        }
      }
      if (int status = p->child_->poll(); status >= 0) {
        p->exit_status_ = status;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return p;  // http_port stays 0: the caller's ASSERT shows the log
  }

  /// SIGTERM, then the exit status (or -1 if it had to be killed after `timeout`).
  int terminate(std::chrono::milliseconds timeout) { return child_->terminate(timeout); }
  /// Sends `sig` (SIGHUP: reload the avatars).
  void signal(int sig) const { child_->signal(sig); }
  /// SIGKILL: a node that dies without a word.
  void kill_now() { child_->kill_now(); }
  std::string log() const { return child_->log(); }
  /// The last `n` characters of the log (where a crash report ends up).
  std::string log_tail(size_t n = 6000) const {
    const std::string all = log();
    return all.size() > n ? all.substr(all.size() - n) : all;
  }
  /// The exit status once it has exited (128 + signal when killed), else -1; does not wait.
  int poll() { return child_->poll(); }
  bool log_contains(const std::string& text, std::chrono::milliseconds timeout = std::chrono::seconds(5)) const {
    return child_->log_contains(text, timeout);
  }
  const std::filesystem::path& dir() const { return dir_; }
  /// The exit status of a server that stopped before it listened, else -1.
  int exit_status() const { return exit_status_; }

  uint16_t http_port = 0;
  uint16_t grpc_port = 0;

 private:
  ServerProcess() = default;
  std::filesystem::path dir_;
  std::unique_ptr<ChildProcess> child_;
  int exit_status_ = -1;
};

}  // namespace splatcast::test
