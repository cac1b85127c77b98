// SHA-256 digests of the files a run was made from (diagram, subsystems, plugins), so a
// results folder says exactly which files produced it (`sha256sum FILE` gives the same).
#pragma once

#include <string>
#include <string_view>

namespace blocksim {

// Lower-case hexadecimal SHA-256 of `bytes` (64 characters).
std::string sha256_hex(std::string_view bytes);

// The same of a file's contents; "" when it cannot be read.
std::string sha256_file_hex(const std::string& path);

}  // namespace blocksim
