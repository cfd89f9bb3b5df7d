// Names of the error codes, for logs and tests.
#include "splatcast/core/result.h"

namespace splatcast::core {

const char* error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::kUnknown: return "unknown";
    case ErrorCode::kInvalidArgument: return "invalid argument";
    case ErrorCode::kInvalidData: return "invalid data";
    case ErrorCode::kLimit: return "limit exceeded";
    case ErrorCode::kNotFound: return "not found";
    case ErrorCode::kUnauthenticated: return "unauthenticated";
    case ErrorCode::kPermissionDenied: return "permission denied";
    case ErrorCode::kIo: return "i/o";
    case ErrorCode::kNetwork: return "network";
    case ErrorCode::kUnavailable: return "unavailable";
    case ErrorCode::kOutOfMemory: return "out of memory";
    case ErrorCode::kPipeline: return "pipeline";
    case ErrorCode::kDeviceLost: return "device lost";
    case ErrorCode::kInternal: return "internal";
  }
  return "?";
}

}  // namespace splatcast::core
