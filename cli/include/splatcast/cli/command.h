// A program's (or subcommand's) command line, parsed by CLI11: flags are declared up front, bound
// to the variables that hold their defaults, then parse() fills them. What stays the programs' own
// is the --help text (printed as written), the messages of bad values ("--rate: 5000 is outside
// [1, 240]") and the exit codes: a bad command line is a UsageError (exit 2, see run_program).
// Accepted forms: --name value, --name=value, -o value, boolean --name (and --name=false), and
// positional arguments; an unknown flag is refused.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "splatcast/cli/args.h"

namespace splatcast::cli {

class Command {
 public:
  /// `usage`: what -h/--help prints, as is.
  explicit Command(std::string usage);
  ~Command();
  Command(const Command&) = delete;
  Command& operator=(const Command&) = delete;

  /// A string flag ("--name" or "-o,--output"); `value` keeps its default unless given.
  void text(const std::string& names, std::string& value);
  /// A number in [lo, hi], stored into `value` (any arithmetic type, converted as static_cast).
  template <class T>
  void number(const std::string& names, T& value, double lo, double hi) {
    add_number(names, lo, hi, [&value](double v) { value = static_cast<T>(v); });
  }
  /// A number that is only set when given (for defaults known after the parse, e.g. a preset's).
  template <class T>
  void number(const std::string& names, std::optional<T>& value, double lo, double hi) {
    add_number(names, lo, hi, [&value](double v) { value = static_cast<T>(v); });
  }
  /// `count` comma-separated numbers ("1,0,2").
  void numbers(const std::string& names, std::vector<double>& value, size_t count);
  /// A boolean flag: --name sets it, --name=false clears it.
  void toggle(const std::string& names, bool& value);
  /// The positional arguments, in order (none are accepted unless this is called).
  void positionals(std::vector<std::string>& value);
  /// Values (from a config file) used where the command line does not give the flag: pairs of
  /// flag name without dashes and value. An unknown name is a UsageError.
  void defaults(std::vector<std::pair<std::string, std::string>> values);

  /// Parses argv[first..]. Returns false when help was asked for (the usage is printed, nothing
  /// else is checked); throws UsageError on a bad command line.
  bool parse(int argc, char** argv, int first = 1);
  /// Whether the flag was given (on the command line or as a default), by name without dashes.
  bool given(const std::string& name) const;

 private:
  void add_number(const std::string& names, double lo, double hi, std::function<void(double)> store);
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace splatcast::cli
