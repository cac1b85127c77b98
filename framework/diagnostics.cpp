#include "framework/diagnostics.hpp"

#include <cstdio>

namespace blocksim {

std::string describe_control_character(const std::string& s) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7f) {
      const char* what = c == '\n' ? "a newline" : c == '\r' ? "a carriage return" : c == '\t' ? "a tab" : nullptr;
      char code[8];
      std::snprintf(code, sizeof code, "0x%02x", c);
      return std::string(what ? what : std::string("the control character ") + code) + " at character " +
             std::to_string(i + 1);
    }
  }
  return {};
}

std::string safe_snippet(const std::string& s, std::size_t max) {
  std::string out;
  std::size_t shown = 0;
  for (std::size_t i = 0; i < s.size(); ++i, ++shown) {
    if (shown == max) return out + "...";
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
    } else {
      char code[8];
      std::snprintf(code, sizeof code, "\\x%02x", c);
      out += code;
    }
  }
  return out;
}

std::string format_diagnostic(const std::string& file, const Diagnostic& d) {
  std::string out = file;
  if (d.line > 0) {
    out += ":" + std::to_string(d.line) + ":" + std::to_string(d.column);
  } else if (!d.path.empty()) {
    out += ": " + d.path;
  }
  out += ": " + d.message;
  return out;
}

std::string Diagnostics::to_string(const std::string& file) const {
  std::string out;
  for (const auto& d : items_) out += format_diagnostic(file, d) + "\n";
  return out;
}

InputError::InputError(std::string file, Diagnostics diags)
    : std::runtime_error(diags.to_string(file)), diags_(std::move(diags)) {}

InputError::InputError(const std::string& message) : std::runtime_error(message) {
  diags_.error("", message);
}

}  // namespace blocksim
