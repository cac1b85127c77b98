#include "blocks/arm/reference.hpp"

#include <algorithm>
#include <cmath>

namespace blocksim::blocks {

Reference::Reference(const Settings& s)
    : quintic_(s.kind == "quintic"),
      a_(s.a),
      w_(s.w),
      q0_(s.q_start),
      q1_(s.q_end),
      t_start_(s.t_start),
      duration_(s.duration) {
  Eigen::Index n;
  if (quintic_) {
    if (q0_.size() == 1 && q1_.size() > 1) q0_ = Eigen::VectorXd::Constant(q1_.size(), q0_[0]);
    if (q0_.size() != q1_.size())
      reject(s.q_end, "has " + std::to_string(q1_.size()) + " elements, q_start has " + std::to_string(q0_.size()));
    n = q1_.size();
  } else {
    if (w_.size() == 1 && a_.size() > 1) w_ = Eigen::VectorXd::Constant(a_.size(), w_[0]);
    if (w_.size() != a_.size())
      reject(s.w, "has " + std::to_string(w_.size()) + " elements, a has " + std::to_string(a_.size()));
    n = a_.size();
    offset_ = broadcast(s.offset, static_cast<int>(n), "one per element of a");
  }
  const int ni = static_cast<int>(n);
  if (!quintic_) trig_ = declare_scratch([n] { return Trig(n); });
  declare_output("yr", ni, &Reference::calc_yr, Feedthrough::none(), "n");
  declare_output("yrd", ni, &Reference::calc_yrd, Feedthrough::none(), "n");
  declare_output("yrdd", ni, &Reference::calc_yrdd, Feedthrough::none(), "n");
}

void Reference::calc_yr(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const { derivative(0, ctx, y); }
void Reference::calc_yrd(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const { derivative(1, ctx, y); }
void Reference::calc_yrdd(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const { derivative(2, ctx, y); }

const Reference::Trig& Reference::trig_at(const Context& ctx) const {
  Trig& g = ctx.scratch(trig_);
  const double t = ctx.time();
  if (!(g.t == t)) {
    for (Eigen::Index i = 0; i < g.s.size(); ++i) {
      const double wt = w_[i] * t;
      g.s[i] = std::sin(wt);
      g.c[i] = std::cos(wt);
    }
    g.t = t;
  }
  return g;
}

void Reference::derivative(int order, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  if (!quintic_) {
    const Trig& g = trig_at(ctx);
    for (Eigen::Index i = 0; i < y.size(); ++i) {
      if (order == 0)
        y[i] = a_[i] * (1.0 - g.c[i]) + offset_[i];
      else if (order == 1)
        y[i] = a_[i] * w_[i] * g.s[i];
      else
        y[i] = a_[i] * w_[i] * w_[i] * g.c[i];
    }
    return;
  }
  const double t = ctx.time();
  const double s = std::clamp((t - t_start_) / duration_, 0.0, 1.0);
  const double T = duration_;
  double f;
  if (order == 0)
    f = s * s * s * (10 - 15 * s + 6 * s * s);
  else if (order == 1)
    f = 30 * s * s * (1 - s) * (1 - s) / T;
  else
    f = 60 * s * (1 - s) * (1 - 2 * s) / (T * T);
  y = f * (q1_ - q0_);
  if (order == 0) y += q0_;
}

void Reference::time_breakpoints(double, double, std::vector<double>& out) const {
  if (!quintic_) return;
  out.push_back(t_start_);
  out.push_back(t_start_ + duration_);
}

BlockType Reference::type() {
  using nlohmann::json;
  ParamList<Settings> p;
  p.add(&Settings::kind, ParamSpec::string("kind", "cosine", {"cosine", "quintic"}, "trajectory family"));
  p.add(&Settings::a, ParamSpec::vector("a", json::array({1.0, 0.5}), "cosine: amplitude a in a (1 - cos(w t)) [rad]"));
  p.add(&Settings::w, ParamSpec::vector("w", json::array({1.0, 2.0}), "cosine: angular frequency w [rad/s]"));
  p.add(&Settings::offset,
        ParamSpec::vector("offset", 0.0, "cosine: yr = offset + a (1 - cos(w t)), the start pose [rad]"));
  p.add(&Settings::q_start, ParamSpec::vector("q_start", 0.0, "quintic: start position [rad]"));
  p.add(&Settings::q_end, ParamSpec::vector("q_end", json::array({1.0, 0.5}), "quintic: end position [rad]"));
  p.add(&Settings::t_start, ParamSpec::number("t_start", 0.0, "quintic: start time [s]"));
  p.add(&Settings::duration, ParamSpec::number("duration", 1.0, "quintic: duration [s]").positive());
  return make_block_type<Reference>("reference",
                                    "joint reference yr with yr' and yr'' (cosine or quintic rest-to-rest)",
                                    std::move(p), BlockRole::source);
}

}  // namespace blocksim::blocks
