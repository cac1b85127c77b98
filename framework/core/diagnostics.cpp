#include "framework/core/diagnostics.hpp"

#include <algorithm>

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

// NOLINTNEXTLINE(performance-unnecessary-value-param): the signature is the plugins' ABI.
InputError::InputError(std::string file, Diagnostics diags)
    : std::runtime_error(diags.to_string(file)), diags_(std::move(diags)) {}

InputError::InputError(const std::string& message) : std::runtime_error(message) { diags_.error("", message); }

std::string did_you_mean(const std::string& word, const std::vector<std::string>& known) {
  if (word.size() > 64) return "";
  // Levenshtein distance, small strings only.
  auto distance = [](const std::string& a, const std::string& b) {
    std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
      cur[0] = i;
      for (std::size_t j = 1; j <= b.size(); ++j)
        cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      std::swap(prev, cur);
    }
    return prev[b.size()];
  };
  std::string best;
  std::size_t best_d = 0;
  for (const auto& k : known) {
    if (k.size() > 64) continue;
    const std::size_t d = distance(word, k);
    const std::size_t limit = k.size() <= 3 ? 1 : 2;
    if (d <= limit && (best.empty() || d < best_d)) {
      best = k;
      best_d = d;
    }
  }
  return best.empty() ? "" : " (did you mean \"" + best + "\"?)";
}

}  // namespace blocksim
