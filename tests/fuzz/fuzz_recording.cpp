// libFuzzer target: a room recording (.scr) from an untrusted file, read to its end or to where
// it stops; every record handed out must carry a payload of its type that parses.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "splatcast/protocol/recording.h"

using namespace splatcast;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto reader = protocol::RecordingReader::from_bytes(std::string_view(reinterpret_cast<const char*>(data), size));
  if (!reader) return 0;
  uint64_t last = (*reader)->offset();
  while (auto r = (*reader)->next()) {
    if ((*reader)->offset() <= last) std::abort();  // always forward
    last = (*reader)->offset();
    if (r->type == protocol::RecordType::kFrame && !proto::PoseFrame().ParseFromString(r->payload)) std::abort();
  }
  if ((*reader)->offset() > size) std::abort();
  return 0;
}
