// Diagnostics: user-facing problems found while loading, checking or running a diagram.
//
// Every problem carries where it is: a JSON pointer into the diagram file
// ("/blocks/3/params/tau_r") and, for syntax errors, a line and column.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace blocksim {

struct Diagnostic {
  std::string path;     // JSON pointer, "" for the whole file
  std::string message;  // what is wrong, with the values involved
  int line = 0;         // 1-based, 0 when unknown
  int column = 0;
};

// Formats "file:line:col: message" or "file: /json/path: message".
std::string format_diagnostic(const std::string& file, const Diagnostic& d);

// The first control character (bytes 0-31 and 127) in `s` described ("a newline at
// character 4"), or "" when there is none: for messages about labels and names.
std::string describe_control_character(const std::string& s);

// At most `max` characters of untrusted text (a file that is not JSON, say) for a message:
// printable ASCII kept, anything else as \xNN, "..." when cut.
std::string safe_snippet(const std::string& s, std::size_t max = 40);

// " (did you mean \"simulation\"?)" when one of `known` is within a few edits of `word`
// (a misspelling), else "".
std::string did_you_mean(const std::string& word, const std::vector<std::string>& known);

class Diagnostics {
 public:
  void error(std::string path, std::string message) { items_.push_back({std::move(path), std::move(message)}); }
  void add(Diagnostic d) { items_.push_back(std::move(d)); }
  bool empty() const { return items_.empty(); }
  std::size_t size() const { return items_.size(); }
  const std::vector<Diagnostic>& items() const { return items_; }
  std::string to_string(const std::string& file) const;

 private:
  std::vector<Diagnostic> items_;
};

// Thrown when a diagram (or a command-line option) is bad input. Exit code 2.
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, Diagnostics diags);
  explicit InputError(const std::string& message);
  const Diagnostics& diagnostics() const { return diags_; }

 private:
  Diagnostics diags_;
};

// Thrown when a simulation fails at run time (solver failure, non-finite signal). Exit code 1.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace blocksim
