// Where something is in a diagram: a JSON pointer (RFC 6901, "/blocks/3/params/tau_r"), the
// one path syntax of every message, and the Origin of a piece that may have come out of a
// subsystem file.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "framework/core/diagnostics.hpp"

namespace blocksim {

class JsonPath {
 public:
  JsonPath() = default;  // the whole document
  // A path given as text: a JSON pointer already escaped, or a command-line option's name
  // ("--log") for values that did not come from a file.
  static JsonPath raw(std::string text) {
    JsonPath p;
    p.s_ = std::move(text);
    return p;
  }
  // One level down: an object member (its key escaped: "~" -> "~0", "/" -> "~1") or an
  // array element.
  JsonPath operator/(std::string_view key) const;
  JsonPath operator/(const char* key) const { return *this / std::string_view(key); }
  JsonPath operator/(const std::string& key) const { return *this / std::string_view(key); }
  JsonPath operator/(std::size_t index) const;
  JsonPath operator/(int index) const { return *this / static_cast<std::size_t>(index); }

  const std::string& str() const { return s_; }
  operator const std::string&() const { return s_; }  // NOLINT: a path is used as its text
  bool empty() const { return s_.empty(); }
  // The path up to (not including) the first occurrence of member `key`: "/connections/3"
  // of "/connections/3/to/1" and "to".
  JsonPath before(std::string_view key) const;
  bool operator==(const JsonPath&) const = default;

 private:
  std::string s_;
};

// Where a piece of a diagram was written. In the top diagram: a JSON pointer into it. Out
// of a subsystem file: the pointer in that file, how the file was reached ("via": the
// subsystem instances and files on the way), and the subsystem block of the top diagram
// under which messages are filed.
struct Origin {
  JsonPath path;    // in the file the piece was written in
  JsonPath anchor;  // nested pieces: the outermost subsystem block in the top diagram
  std::string via;  // "" in the top diagram; `subsystem "controller" (subsystems/c.json)`

  Origin() = default;
  Origin(JsonPath p) : path(std::move(p)) {}  // NOLINT: a top-level path is an origin
  bool nested() const { return !via.empty(); }
  template <class K>
  Origin operator/(const K& key) const {
    Origin o = *this;
    o.path = path / key;
    return o;
  }
  // The same place seen from the diagram that uses the file as subsystem `block` (at
  // `block_path` in that diagram), whose file is `file`.
  Origin through(const std::string& block, const std::string& file, const JsonPath& block_path) const;
  // "/blocks/3", or `subsystem "controller" (c.json): /blocks/1` for a nested piece.
  std::string describe() const;
};

// Files `message` under `at`: at its path in the top diagram, or under the subsystem block
// with the chain of files and the path inside the innermost one, as parse errors inside a
// subsystem file are.
void report(Diagnostics& diags, const Origin& at, const std::string& message);

}  // namespace blocksim
