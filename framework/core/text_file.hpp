// Reading a whole text file that a user names (a diagram, a sweep spec, a URDF): a regular
// file of bounded size, or a clear problem in the diagnostics.
#pragma once

#include <cstddef>
#include <string>

#include "framework/core/diagnostics.hpp"

namespace blocksim {

// The largest text file blocksim reads (64 MiB): a diagram or spec larger than that is
// refused before it is read.
inline constexpr std::size_t kMaxTextFileBytes = 64u << 20;

// A regular file of at most kMaxTextFileBytes read whole into `text`; false (with the
// problem at "" in diags) when it is missing, a folder, a pipe or device, unreadable or too
// large. `what` names the kind of file in messages ("diagram", "sweep spec").
bool read_text_file(const std::string& path, std::string& text, Diagnostics& diags, const char* what);

}  // namespace blocksim
