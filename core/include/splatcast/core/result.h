// Result<T>: a value or an Error whose message names what was wrong (used at every boundary).
#pragma once

#include <fmt/format.h>

#include <cstdint>
#include <cstdlib>
#include <string>
#include <utility>
#include <variant>

namespace splatcast::core {

/// What kind of failure an Error is, for callers that branch on it (the message is for people).
enum class ErrorCode : uint8_t {
  kUnknown = 0,        // not classified
  kInvalidArgument,    // an option or argument the caller gave is wrong
  kInvalidData,        // bytes (a file, a message) break their format's rules; `field` names where
  kLimit,              // a configured limit is exceeded (sizes, counts, rates)
  kNotFound,           // a file, avatar, room or endpoint does not exist
  kUnauthenticated,    // no credentials, or they do not verify (HTTP 401, gRPC 16)
  kPermissionDenied,   // credentials verified but not allowed (HTTP 403, gRPC 7)
  kIo,                 // the operating system refused a read or write
  kNetwork,            // a connection could not be made or was lost
  kUnavailable,        // the device or service is not there (no Vulkan device, server not listening)
  kOutOfMemory,        // host or device memory ran out
  kPipeline,           // a shader or pipeline the device refused to build
  kDeviceLost,         // the GPU device was lost
  kInternal,           // a broken invariant of this program
};
const char* error_code_name(ErrorCode code);

struct Error {
  std::string message;
  ErrorCode code = ErrorCode::kUnknown;
  std::string field;  // the field, tensor or stage the error is about, when known

  /// The same error with its code (and field) set: `make_error(...).with(ErrorCode::kLimit)`.
  Error with(ErrorCode c, std::string f = {}) && {
    code = c;
    if (!f.empty()) field = std::move(f);
    return std::move(*this);
  }
};

/// Builds an Error from a fmt format string.
template <typename... Args>
Error make_error(fmt::format_string<Args...> format, Args&&... args) {
  return Error{fmt::format(format, std::forward<Args>(args)...), ErrorCode::kUnknown, {}};
}

/// Builds an Error of a given kind.
template <typename... Args>
Error make_error(ErrorCode code, fmt::format_string<Args...> format, Args&&... args) {
  return Error{fmt::format(format, std::forward<Args>(args)...), code, {}};
}

/// A value of type T or an Error. Accessing the wrong alternative is a programming error.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::move(value)) {}         // NOLINT(google-explicit-constructor)
  Result(Error error) : state_(std::move(error)) {}     // NOLINT(google-explicit-constructor)

  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & { return check(), std::get<0>(state_); }
  const T& value() const& { return check(), std::get<0>(state_); }
  T&& value() && { return check(), std::get<0>(std::move(state_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const Error& error() const { return std::get<1>(state_); }
  const std::string& message() const { return error().message; }
  ErrorCode code() const { return error().code; }

 private:
  void check() const {
    if (!ok()) {
      fmt::print(stderr, "fatal: Result accessed without a value: {}\n", std::get<1>(state_).message);
      std::abort();
    }
  }
  std::variant<T, Error> state_;
};

/// Success or an Error, for operations without a value.
using Status = Result<std::monostate>;
inline Status ok_status() { return Status(std::monostate{}); }

}  // namespace splatcast::core
