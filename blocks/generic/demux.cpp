#include "blocks/generic/demux.hpp"

namespace blocksim::blocks {

Demux::Demux(const Settings& s) {
  const std::vector<int> sizes = port_sizes(s.sizes);
  int total = 0;
  for (int s : sizes) {
    offsets_.push_back(total);
    total += s;
  }
  u_ = declare_input("u", total, "sum(sizes)");
  for (std::size_t i = 0; i < sizes.size(); ++i)
    declare_output("y" + std::to_string(i + 1), sizes[i], Feedthrough::of({u_}), "sizes[" + std::to_string(i) + "]");
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    SparsityPattern p;
    for (int k = 0; k < sizes[i]; ++k) p.emplace_back(k, offsets_[i] + k);
    declare_sparsity(JacobianPart::dy_du(static_cast<int>(i), u_), std::move(p));
  }
}

void Demux::calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  y = ctx.input(u_).segment(offsets_[static_cast<std::size_t>(port)], y.size());
}

void Demux::calc_jacobian(const Context&, const BlockJacobian& J) const {
  for (int p = 0; p < num_outputs(); ++p) J.values(JacobianPart::dy_du(p, u_)).setOnes();
}

BlockType Demux::type() {
  ParamList<Settings> p;
  p.add(&Settings::sizes, ParamSpec::vector("sizes", nlohmann::json::array({1, 1}), "size of each output"));
  return make_block_type<Demux>("demux", "splits u into y1, y2, ... of the given sizes", std::move(p),
                                BlockRole::operator_);
}

}  // namespace blocksim::blocks
