// cli::Command on CLI11 (Debian's libcli11-dev). CLI11 is kept to this one translation unit: it is
// a large header library, and the programs only see command.h.
#include "splatcast/cli/command.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace splatcast::cli {

struct Command::State {
  explicit State(std::string text) : usage(std::move(text)) {}
  struct Number {
    CLI::Option* option;
    std::string raw;
    double lo, hi;
    std::function<void(double)> store;
  };
  struct List {
    CLI::Option* option;
    std::string raw;
    std::vector<double>* value;
    size_t count;
  };
  CLI::App app;
  std::string usage;
  std::vector<std::unique_ptr<Number>> numbers;
  std::vector<std::unique_ptr<List>> lists;
  std::vector<std::pair<std::string, std::string>> defaults;
};

namespace {

// "--rate" of "-r,--rate" (the long name, as messages print it).
std::string display_name(const CLI::Option* option) {
  const auto& longs = option->get_lnames();
  if (!longs.empty()) return "--" + longs.front();
  return "-" + option->get_snames().front();
}

}  // namespace

Command::Command(std::string usage) : state_(std::make_unique<State>(std::move(usage))) {
  CLI::App& app = state_->app;
  app.set_help_flag();       // -h/--help print the program's own text (parse() looks for them first)
  app.allow_extras(true);    // unknown flags are refused below, in the programs' words
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);  // the last one wins
}

Command::~Command() = default;

void Command::text(const std::string& names, std::string& value) { state_->app.add_option(names, value); }

void Command::add_number(const std::string& names, double lo, double hi, std::function<void(double)> store) {
  auto n = std::make_unique<State::Number>();
  n->lo = lo;
  n->hi = hi;
  n->store = std::move(store);
  n->option = state_->app.add_option(names, n->raw);
  state_->numbers.push_back(std::move(n));
}

void Command::numbers(const std::string& names, std::vector<double>& value, size_t count) {
  auto l = std::make_unique<State::List>();
  l->value = &value;
  l->count = count;
  l->option = state_->app.add_option(names, l->raw);
  state_->lists.push_back(std::move(l));
}

void Command::toggle(const std::string& names, bool& value) { state_->app.add_flag(names, value); }

void Command::positionals(std::vector<std::string>& value) {
  state_->app.add_option("arguments", value)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

void Command::defaults(std::vector<std::pair<std::string, std::string>> values) { state_->defaults = std::move(values); }

bool Command::parse(int argc, char** argv, int first) {
  std::vector<std::string> args;
  for (int i = first; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      fmt::print("{}", state_->usage);
      return false;
    }
    args.push_back(a);
  }
  CLI::App& app = state_->app;
  // Defaults go first: with TakeLast, the command line's own value wins.
  std::vector<std::string> tokens;
  for (const auto& [name, value] : state_->defaults) {
    if (app.get_option_no_throw("--" + name) == nullptr) throw UsageError{"unknown flag --" + name};
    tokens.push_back("--" + name + "=" + value);
  }
  tokens.insert(tokens.end(), args.begin(), args.end());
  std::vector<std::string> reversed(tokens.rbegin(), tokens.rend());  // CLI11 takes them last-first
  try {
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    throw UsageError{e.what()};
  }
  for (const std::string& extra : app.remaining()) {
    if (extra.size() > 1 && extra[0] == '-' && !std::isdigit(static_cast<unsigned char>(extra[1])) && extra[1] != '.') {
      const auto eq = extra.find('=');
      throw UsageError{"unknown flag " + (extra[1] == '-' ? extra.substr(0, eq) : "-" + extra.substr(0, eq))};
    }
    throw UsageError{"unexpected argument '" + extra + "'"};
  }
  // Numbers: the programs' own parsing and messages.
  auto to_number = [](const std::string& text, double& out) {
    char* end = nullptr;
    out = std::strtod(text.c_str(), &end);
    return end != text.c_str() && *end == '\0' && std::isfinite(out);
  };
  for (const auto& n : state_->numbers) {
    if (n->option->count() == 0) continue;
    const std::string name = display_name(n->option);
    double v = 0;
    if (!to_number(n->raw, v)) throw UsageError{name + ": '" + n->raw + "' is not a number"};
    if (v < n->lo || v > n->hi) throw UsageError{fmt::format("{}: {} is outside [{}, {}]", name, v, n->lo, n->hi)};
    n->store(v);
  }
  for (const auto& l : state_->lists) {
    if (l->option->count() == 0) continue;
    const std::string name = display_name(l->option);
    std::vector<double> out;
    std::stringstream ss(l->raw);
    std::string part;
    while (std::getline(ss, part, ',')) {
      double v = 0;
      if (!to_number(part, v)) throw UsageError{name + ": '" + l->raw + "' is not a list of numbers"};
      out.push_back(v);
    }
    if (out.size() != l->count) throw UsageError{fmt::format("{}: needs {} comma-separated numbers", name, l->count)};
    *l->value = std::move(out);
  }
  return true;
}

bool Command::given(const std::string& name) const {
  const CLI::Option* option = state_->app.get_option_no_throw("--" + name);
  if (option == nullptr) option = state_->app.get_option_no_throw("-" + name);
  return option != nullptr && option->count() > 0;
}

}  // namespace splatcast::cli
