// transport_delay: y(t) = u(t - delay), and `initial` while t - delay is before the run's
//   start. inputs: u (size len(initial) or `size`); outputs: y (same size), no direct
//   feedthrough (a delay breaks an algebraic loop). No states.
//   The input's history is recorded by the engine at the end of every accepted step and on
//   both sides of every event (Block::record_history): y is the polynomial through the six
//   recorded points nearest t - delay on the stretch between two of the input's jumps

//   History older than two delays is dropped as the run goes (memory bounded by the steps
//   in two delays).
#pragma once

#include <vector>

#include "blocks/generic/delay_history.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class TransportDelay final : public Block {
 public:
  struct Settings {
    double delay;
    Eigen::VectorXd initial;
    int size;
  };
  explicit TransportDelay(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  double history_delay() const override { return delay_; }
  void reset_history(const Context& ctx) const override;
  bool record_history(const Context& ctx, double t) const override;
  // No partial derivatives: the output is a function of time (the past) only.
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context&, const BlockJacobian&) const override {}
  static BlockType type();

 private:
  double delay_;
  Eigen::VectorXd initial_;
  int u_;
  ScratchIndex<DelayHistory> history_;
};

}  // namespace blocksim::blocks
