// Small helpers shared by the Splatcast programs: UsageError and exit codes (run_program), lists,
// the environment, percentiles, the descriptor limit and process CPU time. The command lines
// themselves are cli::Command (command.h, on CLI11).
#pragma once

#include <fmt/format.h>
#include <sys/resource.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace splatcast::cli {

struct UsageError {
  std::string message;
};

/// The non-empty items of a comma-separated list ("a,,b" is a and b).
inline std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

/// An environment variable's value, or empty.
inline std::string env(const char* name) {
  const char* value = std::getenv(name);
  return value ? std::string(value) : std::string();
}

/// The body of a program's main(): a UsageError becomes exit code 2 and a pointer to --help.
template <class Body>
int run_program(const char* name, Body&& body) {
  try {
    return body();
  } catch (const UsageError& e) {
    fmt::print(stderr, "error: {}\n(run {} --help)\n", e.message, name);
    return 2;
  }
}

/// The p-quantile (0..1) of `values` by rank; reorders them. 0 for none.
template <class T>
double percentile(std::vector<T>& values, double p) {
  if (values.empty()) return 0;
  const size_t k = std::min(values.size() - 1, static_cast<size_t>(p * static_cast<double>(values.size())));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return static_cast<double>(values[k]);
}

/// Thousands of sockets (a load generator): the descriptor limit lifted to the hard limit.
inline void raise_open_file_limit() {
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) == 0) {
    limit.rlim_cur = limit.rlim_max;
    setrlimit(RLIMIT_NOFILE, &limit);
  }
}

/// User and system CPU time of this process so far, in seconds (a load generator's own cost).
inline double process_cpu_seconds() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return 0;
  auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6; };
  return seconds(u.ru_utime) + seconds(u.ru_stime);
}

}  // namespace splatcast::cli
