#include "framework/core/text_file.hpp"

#include <filesystem>
#include <fstream>

namespace blocksim {

namespace fs = std::filesystem;

bool read_text_file(const std::string& path, std::string& text, Diagnostics& diags, const char* what) {
  std::error_code ec;
  const fs::path p(path);
  if (!fs::exists(p, ec)) {
    diags.error("", "no such file");
    return false;
  }
  if (fs::is_directory(p, ec)) {
    diags.error("", std::string("is a directory, not a ") + what + " file");
    return false;
  }
  if (!fs::is_regular_file(p, ec)) {
    // A FIFO or a device would block the reader (and ignore signals) or never end.
    diags.error("", std::string("is not a regular file (a pipe, device or socket); blocksim reads ") + what +
                        " files from regular files");
    return false;
  }
  std::ifstream in(p, std::ios::binary);
  if (!in) {
    diags.error("", "cannot be read (permission denied?)");
    return false;
  }
  if (fs::file_size(p, ec) > kMaxTextFileBytes) {
    diags.error("", "is larger than " + std::to_string(kMaxTextFileBytes >> 20) + " MiB; not a " + what);
    return false;
  }
  text.assign(static_cast<std::size_t>(fs::file_size(p, ec)), '\0');  // one copy of the file, no more
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  return true;
}

}  // namespace blocksim
