// The description of a `blocksim run` (what stats.json and the results files say about it),
// made the same way for the command line and for Python's Diagram.run(out=...).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "framework/loader/diagram_loader.hpp"
#include "framework/output/run_description.hpp"

namespace blocksim {

// `formats` empty: the diagram's output.format (else csv); `compression` unset: the
// diagram's. `plugins` are the libraries loaded before the diagram (--plugin), recorded
// with their digests. Throws InputError for an unknown format or compression, naming
// `option` ("--format", or Python's keyword).
RunDescription describe_run(const LoadedDiagram& d, const std::string& file, const SimulationSettings& settings,
                            const std::vector<std::string>& plugins, const std::vector<std::string>& formats,
                            const std::optional<std::string>& compression,
                            const std::string& format_option = "--format",
                            const std::string& compression_option = "--compression");

// One entry of a log list given to a run (--log, Python's log=): "SIGNAL", or "SIGNAL:K" to
// log it every K-th output time. Throws InputError naming `option` for a bad K.
LogSpec parse_log_entry(const std::string& entry, const std::string& option);

}  // namespace blocksim
