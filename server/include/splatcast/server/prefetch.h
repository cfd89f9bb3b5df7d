// Cache hints for the fan-out's loops over viewers. At thousands of viewers each one's state has
// left the cache since its last frame (a frame period ago), so the loops ask the CPU for the next
// ones' ahead of use. A prefetch is a hint: no access, no fault, whatever the address.
#pragma once

#include <array>
#include <cstddef>

namespace splatcast::server {

/// How far ahead the fan-out's loops prefetch.
inline constexpr size_t kPrefetchAhead = 4;

struct HotRange {
  const void* begin = nullptr;
  size_t bytes = 0;
};

inline void prefetch_range(const HotRange& range) {
  const char* at = static_cast<const char*>(range.begin);
  for (size_t line = 0; line < range.bytes; line += 64) __builtin_prefetch(at + line, 1);
}

/// Where a connection's state lies that a wake and its write touch: 0, 1 the connection's (the
/// allocation's head, the outbox through the read probe); 2, 3 the transport's.
using HotRanges = std::array<HotRange, 4>;

/// The first `count` ranges.
inline void prefetch_hot(const HotRanges& ranges, size_t count = std::tuple_size_v<HotRanges>) {
  for (size_t i = 0; i < count; ++i) prefetch_range(ranges[i]);
}

}  // namespace splatcast::server
