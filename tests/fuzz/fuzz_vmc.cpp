// libFuzzer target: untrusted UDP datagrams through the VMC receiver (oscpack's parsing, the
// humanoid rig, the retarget and the expression map), and the expression map's JSON.
//
// The input is split at "\n--\n" into several datagrams fed in order, so a fuzzed stream can
// build a rig and then break it. Every frame that comes out must be a valid pose.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string_view>
#include <vector>

#include "splatcast/core/pose.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/mocap/vmc.h"

using namespace splatcast;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::vector<float> rest = core::standard_rest_joints();
  mocap::VmcReceiver receiver(rest, mocap::default_expression_map(), {}, [](const std::string&) {});
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  int64_t t = 1'700'000'000'000'000;
  // OSC reads 4-byte words in place, as the publisher's aligned receive buffer lets it.
  alignas(8) static char buffer[65536];
  size_t at = 0;
  while (at <= all.size()) {
    size_t end = all.find("\n--\n", at);
    if (end == std::string_view::npos) end = all.size();
    const std::string_view part = all.substr(at, std::min<size_t>(end - at, sizeof(buffer)));
    std::copy(part.begin(), part.end(), buffer);
    receiver.feed(std::as_bytes(std::span(buffer, part.size())), t);
    t += 5000;
    if (auto f = receiver.take_frame(t + 20'000)) {
      if (!core::validate_pose(f->pose)) std::abort();
    }
    at = end + 4;
  }
  (void)mocap::parse_expression_map(all);
  return 0;
}
