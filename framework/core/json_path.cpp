#include "framework/core/json_path.hpp"

namespace blocksim {

JsonPath JsonPath::operator/(std::string_view key) const {
  JsonPath p = *this;
  p.s_.reserve(p.s_.size() + key.size() + 1);
  p.s_ += '/';
  for (char c : key) {
    if (c == '~')
      p.s_ += "~0";
    else if (c == '/')
      p.s_ += "~1";
    else
      p.s_ += c;
  }
  return p;
}

JsonPath JsonPath::operator/(std::size_t index) const {
  JsonPath p = *this;
  p.s_ += '/';
  p.s_ += std::to_string(index);
  return p;
}

JsonPath JsonPath::before(std::string_view key) const {
  const std::string seg = "/" + std::string(key);
  for (std::size_t at = s_.find(seg); at != std::string::npos; at = s_.find(seg, at + 1))
    if (at + seg.size() == s_.size() || s_[at + seg.size()] == '/') return raw(s_.substr(0, at));
  return *this;
}

Origin Origin::through(const std::string& block, const std::string& file, const JsonPath& block_path) const {
  Origin o;
  o.path = path;
  o.anchor = block_path;
  o.via = "subsystem \"" + block + "\" (" + file + ")";
  if (nested()) o.via += ": " + (anchor / "subsystem").str() + ": " + via;
  return o;
}

std::string Origin::describe() const {
  if (!nested()) return path.str();
  return via + ": " + path.str();
}

void report(Diagnostics& diags, const Origin& at, const std::string& message) {
  if (!at.nested()) {
    diags.error(at.path, message);
    return;
  }
  diags.error(at.anchor / "subsystem",
              at.via + ": " + (at.path.empty() ? std::string() : at.path.str() + ": ") + message);
}

}  // namespace blocksim
