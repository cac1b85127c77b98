// expression: outputs written as expressions of t and the block's inputs (Simulink's Fcn
// block, bdsim's FUNCTION, Xcos' EXPRESSION).
//
//   {"type": "expression", "params": {
//      "inputs":  {"q": 2, "qd": 2},
//      "constants": {"Fc": 5, "Fv": 2},
//      "definitions": ["s = Fv*qd[0]"],
//      "outputs": {"tau": ["-Fc*sign(qd[0]) - s", "-Fc*sign(qd[1]) - Fv*qd[1]"]},
//      "zero_crossings": ["qd[0]"]}}
//
//   inputs:  one port per entry of "inputs" (name: size)
//   outputs: one port per entry of "outputs" (an expression, or a list: one per element);
//            an output feeds an input through only when its expressions read it
// Names, functions, definitions and zero crossings with their modes: see
// blocks/equations/equation_block.hpp and the README ("Equations in the diagram").
#pragma once

#include "blocks/equations/equation_block.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Expression final : public EquationBlock {
 public:
  explicit Expression(const Settings& s) : EquationBlock(s, false) {}
  static BlockType type();
};

// The parameters expression and ode share (inputs, constants, definitions, outputs,
// zero_crossings); `outputs_required` for expression.
void add_equation_params(ParamList<EquationBlock::Settings>& p, bool outputs_required);

}  // namespace blocksim::blocks
