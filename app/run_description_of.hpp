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

// The reference runs of `compare` and `stiffness` when none is given.
inline constexpr const char* kCompareReference = "bdf:rtol=1e-12,atol=1e-14";
inline constexpr const char* kStiffnessReference = "bdf:rtol=1e-10,atol=1e-12";

// The reference run of a solver comparison when none is given, for a diagram with sample
// hits: with them, BDF at 1e-12 restarts at every hit and runs out of steps, and a one-step
// rk4 at a tenth of the fastest sample time is exact at the hits ("rk4:dt=..."). Empty for a
// diagram without sample hits (or when that rk4 cannot run it): the usual reference holds.
// `period` gets the fastest sample time.
std::string sampled_reference(const CompiledDiagram& d, const SimulationSettings& settings, double* period = nullptr);

}  // namespace blocksim
