// Command-line flags and small helpers shared by the Splatcast programs. Flags: --name value, --name=value and boolean
// --name; the rest are positional. Unknown flags are refused (typos), numbers are range-checked,
// and a bad flag is a UsageError (exit code 2).
#pragma once

#include <fmt/format.h>
#include <sys/resource.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <initializer_list>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace splatcast::cli {

struct UsageError {
  std::string message;
};

// Flags of one subcommand: --name value, --name=value and boolean --name; the rest are positional.
class Args {
 public:
  Args(int argc, char** argv, int first, std::initializer_list<const char*> booleans) {
    for (int i = first; i < argc; ++i) {
      std::string a = argv[i];
      if (a == "-h" || a == "--help") {
        help = true;
      } else if (a.size() > 1 && a[0] == '-' && !(a.size() > 1 && (std::isdigit(static_cast<unsigned char>(a[1])) || a[1] == '.'))) {
        std::string name = a.substr(a[1] == '-' ? 2 : 1);
        if (const size_t eq = name.find('='); eq != std::string::npos) {
          flags_[name.substr(0, eq)] = name.substr(eq + 1);
          continue;
        }
        if (std::find_if(booleans.begin(), booleans.end(), [&](const char* b) { return name == b; }) != booleans.end()) {
          flags_[name] = "1";
        } else {
          if (i + 1 >= argc) throw UsageError{"flag --" + name + " needs a value"};
          flags_[name] = argv[++i];
        }
      } else {
        positional.push_back(a);
      }
    }
  }
  bool has(const std::string& name) const { return flags_.count(name) > 0; }
  std::string str(const std::string& name, const std::string& fallback = "") {
    used_.push_back(name);
    const auto it = flags_.find(name);
    return it == flags_.end() ? fallback : it->second;
  }
  double num(const std::string& name, double fallback, double lo, double hi) {
    used_.push_back(name);
    const auto it = flags_.find(name);
    if (it == flags_.end()) return fallback;
    char* end = nullptr;
    const double v = std::strtod(it->second.c_str(), &end);
    if (end == it->second.c_str() || *end != '\0' || !std::isfinite(v)) throw UsageError{"--" + name + ": '" + it->second + "' is not a number"};
    if (v < lo || v > hi) throw UsageError{fmt::format("--{}: {} is outside [{}, {}]", name, v, lo, hi)};
    return v;
  }
  std::vector<double> nums(const std::string& name, size_t count, std::vector<double> fallback) {
    used_.push_back(name);
    const auto it = flags_.find(name);
    if (it == flags_.end()) return fallback;
    std::vector<double> out;
    std::stringstream ss(it->second);
    std::string part;
    while (std::getline(ss, part, ',')) {
      char* end = nullptr;
      const double v = std::strtod(part.c_str(), &end);
      if (end == part.c_str() || *end != '\0' || !std::isfinite(v)) throw UsageError{"--" + name + ": '" + it->second + "' is not a list of numbers"};
      out.push_back(v);
    }
    if (out.size() != count) throw UsageError{fmt::format("--{}: needs {} comma-separated numbers", name, count)};
    return out;
  }
  bool flag(const std::string& name) {
    used_.push_back(name);
    const auto it = flags_.find(name);
    return it != flags_.end() && it->second != "false" && it->second != "0";  // a config file's false
  }
  // Refuses flags the subcommand never asked about (typos).
  void finish() const {
    for (const auto& [name, value] : flags_) {
      if (std::find(used_.begin(), used_.end(), name) == used_.end()) throw UsageError{"unknown flag --" + name};
    }
  }

  /// A value from a config file: used unless the command line gives the flag.
  void set_default(const std::string& name, const std::string& value) { flags_.emplace(name, value); }

  bool help = false;
  std::vector<std::string> positional;

 private:
  std::map<std::string, std::string> flags_;
  std::vector<std::string> used_;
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
