#include "blocks/generic/mux.hpp"

namespace blocksim::blocks {

Mux::Mux(const Settings& s) : sizes_(port_sizes(s.sizes)) {
  int total = 0;
  for (std::size_t i = 0; i < sizes_.size(); ++i) {
    declare_input("u" + std::to_string(i + 1), sizes_[i], "sizes[" + std::to_string(i) + "]");
    total += sizes_[i];
  }
  declare_output("y", total, "sum(sizes)");
  int at = 0;
  for (std::size_t i = 0; i < sizes_.size(); ++i) {
    SparsityPattern p;
    for (int k = 0; k < sizes_[i]; ++k) p.emplace_back(at + k, k);
    declare_sparsity(JacobianPart::dy_du(0, static_cast<int>(i)), std::move(p));
    at += sizes_[i];
  }
}

void Mux::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  int at = 0;
  for (std::size_t i = 0; i < sizes_.size(); ++i) {
    y.segment(at, sizes_[i]) = ctx.input(static_cast<int>(i));
    at += sizes_[i];
  }
}

void Mux::calc_jacobian(const Context&, const BlockJacobian& J) const {
  for (int i = 0; i < num_inputs(); ++i) J.values(JacobianPart::dy_du(0, i)).setOnes();
}

BlockType Mux::type() {
  ParamList<Settings> p;
  p.add(&Settings::sizes, ParamSpec::vector("sizes", nlohmann::json::array({1, 1}), "size of each input"));
  return make_block_type<Mux>("mux", "concatenates its inputs: y = [u1; u2; ...]", std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
