// A connection that takes its replies at once.
#include "splatcast/server/local_connection.h"

namespace splatcast::server {

void LocalConnection::wake() {
  while (auto m = outbox().pop(Clock::now())) {
    {
      std::lock_guard lock(mu_);
      if (m->message.has_error()) {
        ++errors_;
        last_error_ = m->message.error().message();
        last_error_code_ = m->message.error().code();
      } else if (m->message.has_welcome()) {
        welcomed_ = true;
        for (const auto& p : m->message.welcome().participants()) {
          if (p.participant_id() == m->message.welcome().participant_id()) stream_id_ = p.stream_id();
        }
      } else if (m->message.has_disconnect()) {
        disconnected_ = true;
        last_error_ = m->message.disconnect().message();
        last_error_code_ = proto::ERROR_UNSPECIFIED;
      }
    }
    written(*m, metrics_);
  }
  answered_.notify_all();
  std::function<void()> callback;
  {
    std::lock_guard lock(mu_);
    callback = on_answer_;
  }
  if (callback) callback();
}

bool LocalConnection::wait_for_welcome(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  answered_.wait_for(lock, timeout, [&] { return welcomed_ || errors_ > 0 || disconnected_; });
  return welcomed_;
}

void LocalConnection::set_on_answer(std::function<void()> callback) {
  std::lock_guard lock(mu_);
  on_answer_ = std::move(callback);
}

void LocalConnection::abort() {
  {
    std::lock_guard lock(mu_);
    disconnected_ = true;
  }
  answered_.notify_all();
}

uint64_t LocalConnection::errors() {
  std::lock_guard lock(mu_);
  return errors_;
}

std::string LocalConnection::last_error() {
  std::lock_guard lock(mu_);
  return last_error_;
}

proto::ErrorCode LocalConnection::last_error_code() {
  std::lock_guard lock(mu_);
  return last_error_code_;
}

bool LocalConnection::welcomed() {
  std::lock_guard lock(mu_);
  return welcomed_;
}

bool LocalConnection::disconnected() {
  std::lock_guard lock(mu_);
  return disconnected_;
}

uint32_t LocalConnection::stream_id() {
  std::lock_guard lock(mu_);
  return stream_id_;
}

}  // namespace splatcast::server
