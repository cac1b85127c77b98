// Sampled subsystems: after a diagram is flattened and its wiring checked, the blocks of
// each subsystem written with "sample_time" leave the flat diagram and become one
// SampledSubsystem block (framework/solve/sampled_subsystem.hpp) holding them as an inner
// diagram. Its inputs are the subsystem's exposed inputs that outer blocks feed, its
// outputs the inner ports outer blocks read (named after the exposed outputs), and every
// logged inner signal is an output of its own, still logged as "controller/law.u".
#pragma once

#include <vector>

#include "framework/solve/compiled_diagram.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/loader/diagram_spec.hpp"

namespace blocksim {

// Rewrites `w` (checked, flat) and the logged ports in `logs` (indices into it); false,
// with the reasons in `diags`, when a sampled subsystem cannot be made.
bool group_sampled_subsystems(const DiagramSpec& spec, Wiring& w, std::vector<PortId>& logs, Diagnostics& diags);

}  // namespace blocksim
