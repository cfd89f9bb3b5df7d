// Text from untrusted input, made safe to put in a log line or an error message.
#pragma once

#include <cctype>
#include <string>
#include <string_view>

namespace splatcast::core {

/// Printable and bounded: at most `max` characters, each non-printable one as '?', "..." after a cut.
inline std::string printable(std::string_view s, size_t max = 64) {
  std::string out;
  for (char c : s.substr(0, max)) out += std::isprint(static_cast<unsigned char>(c)) ? c : '?';
  if (s.size() > max) out += "...";
  return out;
}

}  // namespace splatcast::core
