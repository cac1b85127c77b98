// Running an external program (gnuplot, Graphviz's dot) without a shell: argv as given,
// so no file or diagram name is ever interpreted by one.
#pragma once

#include <string>
#include <vector>

namespace blocksim {

// Runs argv[0] (found on PATH) with argv and waits for it. Throws std::runtime_error when it
// cannot be started (`missing` says how to install it) or exits non-zero (with its output).
void run_external_tool(const std::vector<std::string>& argv, const std::string& missing);

}  // namespace blocksim
