#include "framework/diagnostics.hpp"

namespace blocksim {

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
