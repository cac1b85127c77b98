// ode: continuous states whose derivatives are written as expressions (a model written in
// the diagram, as in Modelica or a MATLAB ode function).
//
//   {"type": "ode", "params": {
//      "states": {"y": [1, 0, 0]},
//      "constants": {"k1": 0.04, "k2": 3e7, "k3": 1e4},
//      "derivatives": ["-k1*y[0] + k3*y[1]*y[2]",
//                      "k1*y[0] - k3*y[1]*y[2] - k2*y[1]^2",
//                      "k2*y[1]^2"]}}
//
//   states:  one vector per entry of "states" (name: initial value or values), laid out in
//            the order of their names
//   derivatives: a list (one state vector) or {"state": [expressions]}
//   inputs, constants, definitions, zero_crossings: as for `expression`
//   outputs: by default one port per state vector, named after it (no feedthrough); or
//            "outputs" as for `expression`
#pragma once

#include "blocks/equations/equation_block.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Ode final : public EquationBlock {
 public:
  explicit Ode(const Settings& s) : EquationBlock(s, true) {}
  static BlockType type();
};

}  // namespace blocksim::blocks
