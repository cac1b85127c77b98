// Command-line overrides of a diagram's values, `--set NAME=VALUE` (ValueOverride, in
// diagram_spec.hpp; LoadOptions::set), applied to the spec
// after it is read and before subsystems are flattened, so every later check sees them:
//
//   plant.m2=6                 a parameter of a top-level block
//   controller.L=70            a parameter a subsystem instance exposes
//   controller/law.K1=2e6      any parameter inside an instance (nested: a/b/c.p)
//   vdp.constants.mu=10        a key inside an object parameter (created when absent)
//   simulation.t_final=2       a simulation setting
//   plant.q0=[0.1,0]           VALUE is JSON when it parses as JSON, else a string
//                              (law.kind=quintic)
//
// A name that does not resolve is reported with what exists there (the blocks of the
// diagram, the keys of "simulation"); a bad value is reported by the check it fails, as if
// the file had it.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "framework/core/diagnostics.hpp"
#include "framework/loader/diagram_spec.hpp"

namespace blocksim {

// "NAME=VALUE"; throws InputError when there is no '=' or NAME is empty.
ValueOverride parse_override(const std::string& arg);

// Applies `overrides` in order (a later one wins); problems go to `diags` at "--set NAME".
void apply_overrides(DiagramSpec& spec, const std::vector<ValueOverride>& overrides, Diagnostics& diags);

}  // namespace blocksim
