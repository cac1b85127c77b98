// Sample times of the blocks of a diagram, as Simulink assigns them: a discrete block has
// its own; a block whose outputs change only when its inputs do (Block::timing() says
// inherits: gain, sum, saturation ...) takes its drivers' when they all have the same one
// (constants aside); a constant is constant; everything else is continuous. `blocksim
// check` prints them, and the loader refuses a discrete block reading, directly or through
// inherited blocks, a signal of another rate.
#pragma once

#include <string>
#include <vector>

#include "framework/solve/compiled_diagram.hpp"
#include "framework/solve/discrete_block.hpp"

namespace blocksim {

struct BlockRate {
  enum Kind { continuous, discrete, inherited, constant };
  Kind kind = continuous;
  SampleTime st;  // discrete and inherited
  // "continuous", "discrete [0.1, 0]", "inherited [0.1, 0]", "constant".
  std::string describe() const;
  // The rate of the signal it outputs: discrete and inherited alike.
  bool sampled() const { return kind == discrete || kind == inherited; }
  bool same_rate(const BlockRate& o) const {
    return sampled() && o.sampled() && st.period == o.st.period && st.offset == o.st.offset;
  }
};

// Per block of `w`, in its order.
std::vector<BlockRate> block_rates(const Wiring& w);

}  // namespace blocksim
