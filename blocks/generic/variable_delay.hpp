// variable_delay: y(t) = u(t - tau(t)), tau an input clipped to [min_delay, max_delay], and
//   `initial` while t - tau is before the run's start. inputs: u (size len(initial) or
//   `size`), tau (1); outputs: y (same size), feedthrough from tau only (not from u: a loop
//   through u is no algebraic loop while tau > 0). No states.
//   The input's history is recorded as for transport_delay (every accepted step, both
//   sides of every event) and kept for two max_delay; y is the same degree-5 polynomial of
//   the nearest recorded points around t - tau.
//   Jumps: where u jumped at t_j (and at the run's start, from `initial` to u(t0)), y jumps
//   where t - tau(t) reaches t_j, a time the engine cannot know in advance: one zero
//   crossing, g = (t - tau) - t_j for the next jump not yet passed, makes it a state event,
//   and the mode (how many jumps t - tau has passed) picks the side of the jump y is read
//   on, so the located event time gives the value after it. t - tau is taken to be
//   non-decreasing (tau' < 1: the delayed signal does not run backwards).
//   Steps: with `min_delay` > 0 the engine keeps every step at most min_delay long, so
//   t - tau is always in the recorded past; with 0 (the default) where tau is shorter than
//   the step the polynomial is extrapolated past the last recorded point (give "max_step"
//   <= the smallest tau for accuracy).
#pragma once

#include "blocks/generic/delay_history.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class VariableDelay final : public Block {
 public:
  struct Settings {
    double min_delay;
    double max_delay;
    Eigen::VectorXd initial;
    int size;
  };
  explicit VariableDelay(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool records_history() const override { return true; }
  double history_step_limit() const override { return min_delay_; }
  void reset_history(const Context& ctx) const override;
  bool record_history(const Context& ctx, double t) const override;
  static BlockType type();

 private:
  // The recorded input and the times it jumped at (jump k of the run is jumps[k - dropped]).
  struct Past {
    DelayHistory history;
    std::vector<double> jumps;
    long dropped = 0;
    double start = 0.0;         // the first time recorded (the run's start)
    bool start_jumped = false;  // whether u(start) differs from `initial` (then jump 0 is the start)
    explicit Past(int n) : history(n) { jumps.reserve(64); }
  };
  double delayed_time(const Context& ctx) const;
  // Jump k's time: +inf when there is none (yet), -inf when it was dropped.
  static double jump_time(const Past& p, long k);

  double min_delay_, max_delay_;
  Eigen::VectorXd initial_;
  int u_, tau_;
  ScratchIndex<Past> past_;
};

}  // namespace blocksim::blocks
