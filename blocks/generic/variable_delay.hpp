// variable_delay: y(t) = u(t - tau(t)), tau an input clipped to [0, max_delay], and `initial`
//   while t - tau is before the run's start. inputs: u (size len(initial) or `size`), tau
//   (1); outputs: y (same size), feedthrough from tau only (not from u: a loop through u is
//   no algebraic loop while tau > 0). No states.
//   The input's history is recorded as for transport_delay (every accepted step, both
//   sides of every event) and kept for two max_delay; y is the same degree-5 polynomial of
//   the nearest recorded points around t - tau. Unlike transport_delay the engine cannot
//   cap the steps at the delay (it changes) nor put the input's jumps at a known time:
//   where tau is shorter than the step, t - tau lies past the last recorded point and the
//   polynomial is extrapolated, and a jump of u reappears without an event (the solver's
//   error control steps across it). Give "max_step" <= the smallest tau for accuracy.
#pragma once

#include "blocks/generic/delay_history.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class VariableDelay final : public Block {
 public:
  struct Settings {
    double max_delay;
    Eigen::VectorXd initial;
    int size;
  };
  explicit VariableDelay(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  bool records_history() const override { return true; }
  void reset_history(const Context& ctx) const override;
  bool record_history(const Context& ctx, double t) const override;
  static BlockType type();

 private:
  double max_delay_;
  Eigen::VectorXd initial_;
  int u_, tau_;
  ScratchIndex<DelayHistory> history_;
};

}  // namespace blocksim::blocks
