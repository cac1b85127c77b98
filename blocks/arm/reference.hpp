// reference: a joint-space reference trajectory with its first two derivatives.
//   outputs: yr, yrd, yrdd (n each, n = len(a) or len(q_start)); no inputs, no states.
//   kind "cosine":  yr = a (1 - cos(w t)), yrd = a w sin(w t), yrdd = a w^2 cos(w t)
//                   (docs/paper.md: a = [1, 0.5], w = [1, 2])
//   kind "quintic": rest-to-rest from q_start at t_start to q_end at t_start + duration,
//                   yr = q_start + (q_end - q_start)(10 s^3 - 15 s^4 + 6 s^5), s in [0, 1];
//                   its start and end are breakpoints.
#pragma once
#include <limits>

#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Reference final : public LeafBlock<Reference> {
 public:
  struct Settings {
    std::string kind;
    Eigen::VectorXd a, w, q_start, q_end, offset;
    double t_start, duration;
  };
  explicit Reference(const Settings& s);
  void time_breakpoints(double t0, double t1, std::vector<double>& out) const override;
  // A source: its outputs depend on t only, every partial derivative is zero.
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context&, const BlockJacobian&) const override {}
  static BlockType type();

 private:
  bool quintic_;
  Eigen::VectorXd a_, w_, q0_, q1_, offset_;
  double t_start_, duration_;
  void calc_yr(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  void calc_yrd(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  void calc_yrdd(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  // The reference (order 0) or its first or second time derivative at t.
  void derivative(int order, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  // Per run: sin(w t) and cos(w t) at the last time asked. The three outputs are evaluated
  // one after the other at the same t (every right-hand side and output pass): one sin
  // and one cos per element instead of two cosines and a sine.
  struct Trig {
    explicit Trig(Eigen::Index n) : s(n), c(n) {}
    double t = std::numeric_limits<double>::quiet_NaN();
    Eigen::VectorXd s, c;
  };
  const Trig& trig_at(const Context& ctx) const;
  ScratchIndex<Trig> trig_;
};

}  // namespace blocksim::blocks
