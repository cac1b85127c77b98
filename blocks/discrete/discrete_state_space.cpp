#include "blocks/discrete/discrete_state_space.hpp"

#include "blocks/generic/state_space.hpp"

namespace blocksim::blocks {

DiscreteStateSpace::DiscreteStateSpace(const Settings& s) : DiscreteStateSpace(s, checked_state_space(s)) {}

// y before the first hit is C x0 (the input is not known yet).
DiscreteStateSpace::DiscreteStateSpace(const Settings& s, const std::pair<Eigen::MatrixXd, Eigen::VectorXd>& d_x0)
    : DiscreteBlock(sample_time_of(s.sample_time), static_cast<int>(s.B.cols()), static_cast<int>(s.C.rows()),
                    s.C * d_x0.second, d_x0.second, "cols(B)", "rows(C)"),
      A_(s.A),
      B_(s.B),
      C_(s.C),
      D_(d_x0.first) {}

void DiscreteStateSpace::step(const Context&, const Eigen::Ref<const Eigen::VectorXd>& xd,
                              const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> xd_next,
                              Eigen::Ref<Eigen::VectorXd> y) const {
  y.noalias() = C_ * xd;
  y.noalias() += D_ * u;
  xd_next.noalias() = A_ * xd;
  xd_next.noalias() += B_ * u;
}

BlockType DiscreteStateSpace::type() {
  using nlohmann::json;
  ParamList<Settings> p;
  p.add(&Settings::A, ParamSpec::matrix("A", json::array({json::array({1.0})}), "state matrix (n x n)"));
  p.add(&Settings::B, ParamSpec::matrix("B", json::array({json::array({1.0})}), "input matrix (n x m)"));
  p.add(&Settings::C, ParamSpec::matrix("C", json::array({json::array({1.0})}), "output matrix (p x n)"));
  p.add(&Settings::D, ParamSpec::matrix("D", std::nullopt, "feedthrough matrix (p x m)").defaults_to("zeros (p x m)"));
  p.add(&Settings::x0, ParamSpec::vector("x0", 0.0, "initial state (number or vector of n)"));
  p.add(&Settings::sample_time, sample_time_param());
  return make_block_type<DiscreteStateSpace>("discrete_state_space",
                                             "linear difference equation x_(k+1) = A x_k + B u_k, y_k = C x_k + D u_k",
                                             std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
