// Running an external program (gnuplot, Graphviz's dot) without a shell: argv as given,
// so no file or diagram name is ever interpreted by one.
#pragma once

#include <atomic>
#include <string>
#include <vector>

namespace blocksim {

// Runs argv[0] (found on PATH) with argv and waits for it. Throws std::runtime_error when it
// cannot be started (`missing` says how to install it) or exits non-zero (with its output).
// A stop request (SIGINT, SIGTERM: set_external_tool_stop) while it runs stops the program
// too (SIGTERM, then SIGKILL after a second) and throws.
void run_external_tool(const std::vector<std::string>& argv, const std::string& missing);

// The flag the command line's signal handler sets; run_external_tool watches it. Null: none.
void set_external_tool_stop(const std::atomic<bool>* flag);

}  // namespace blocksim
