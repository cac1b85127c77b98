#include "blocks/generic/selector.hpp"

#include <cmath>

namespace blocksim::blocks {

Selector::Selector(const Settings& s) {
  if (s.indices.size() == 0) reject(s.indices, "is empty: list at least one index");
  for (Eigen::Index k = 0; k < s.indices.size(); ++k) {
    const double v = s.indices[k];
    if (!(v >= 0 && v < s.size) || std::floor(v) != v)
      reject(s.indices, "[" + std::to_string(k) + "] = " + fmt_number(v) +
                            " is not an index of u: a whole number in [0, " + std::to_string(s.size - 1) +
                            "] (size = " + std::to_string(s.size) + ")");
    indices_.push_back(static_cast<int>(v));
  }
  const int n = static_cast<int>(indices_.size());
  u_ = declare_input("u", s.size, "size");
  declare_output("y", n, Feedthrough::of({u_}), "len(indices)");
  SparsityPattern p;
  for (int k = 0; k < n; ++k) p.emplace_back(k, indices_[static_cast<std::size_t>(k)]);
  declare_sparsity(JacobianPart::dy_du(0, u_), std::move(p));
}

void Selector::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const auto u = ctx.input(u_);
  for (Eigen::Index k = 0; k < y.size(); ++k) y[k] = u[indices_[static_cast<std::size_t>(k)]];
}

void Selector::calc_jacobian(const Context&, const BlockJacobian& J) const {
  J.values(JacobianPart::dy_du(0, u_)).setOnes();
}

BlockType Selector::type() {
  ParamList<Settings> p;
  p.add(&Settings::indices,
        ParamSpec::vector("indices", nlohmann::json::array({0}), "elements of u to output, from 0"));
  p.add(&Settings::size, ParamSpec::integer("size", 1, "size of u").at_least(1).at_most(1e6));
  return make_block_type<Selector>("selector", "y[k] = u[indices[k]]: elements of u by index", std::move(p),
                                   BlockRole::operator_);
}

}  // namespace blocksim::blocks
