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
      } else if (m->message.has_welcome()) {
        welcomed_ = true;
        for (const auto& p : m->message.welcome().participants()) {
          if (p.participant_id() == m->message.welcome().participant_id()) stream_id_ = p.stream_id();
        }
      } else if (m->message.has_disconnect()) {
        disconnected_ = true;
        last_error_ = m->message.disconnect().message();
      }
    }
    written(*m, metrics_);
  }
}

void LocalConnection::abort() {
  std::lock_guard lock(mu_);
  disconnected_ = true;
}

uint64_t LocalConnection::errors() {
  std::lock_guard lock(mu_);
  return errors_;
}

std::string LocalConnection::last_error() {
  std::lock_guard lock(mu_);
  return last_error_;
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
