// The `blocksim` command-line program, callable in-process (tests use this).
#pragma once

#include <iosfwd>

namespace blocksim {

// Exit codes.
inline constexpr int kExitOk = 0;
inline constexpr int kExitSimulationFailed = 1;
inline constexpr int kExitBadInput = 2;

class StopSource;

// Runs the command line. Simulations stop (keeping their results) when `stop` is
// requested: the program's SIGINT/SIGTERM handler requests it.
int blocksim_main(int argc, const char* const* argv, std::ostream& out, std::ostream& err,
                  const StopSource* stop = nullptr);

}  // namespace blocksim
