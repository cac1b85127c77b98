#include "blocks/generic/min_max.hpp"

namespace blocksim::blocks {

MinMax::MinMax(const Settings& s)
    : max_(s.function == "max"),
      reduce_(s.inputs == 1),
      outputs_(reduce_ ? 1 : s.size),
      candidates_(reduce_ ? s.size : s.inputs) {
  if (reduce_) {
    in_.push_back(declare_input("u", s.size, "size"));
  } else {
    for (int j = 0; j < s.inputs; ++j) in_.push_back(declare_input("u" + std::to_string(j + 1), s.size, "size"));
  }
  declare_output("y", outputs_, Feedthrough::of(in_), reduce_ ? "1" : "size");
  if (!reduce_)
    for (int j : in_) declare_sparsity(JacobianPart::dy_du(0, j), diagonal_pattern(s.size));
  declare_modes(Eigen::VectorXi::Zero(outputs_));
  // Zero crossing (i, k): the chosen candidate's lead over the k-th of the others.
  std::vector<std::string> names;
  for (int i = 0; i < outputs_; ++i)
    for (int k = 0; k + 1 < candidates_; ++k)
      names.push_back("y[" + std::to_string(i) + "].other[" + std::to_string(k) + "]");
  declare_zero_crossings(std::move(names));
}

void MinMax::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  for (int i = 0; i < outputs_; ++i) y[i] = candidate(ctx, i, ctx.mode(i));
}

void MinMax::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  const int per = candidates_ - 1;
  for (int i = 0; i < outputs_; ++i) {
    const int c = ctx.mode(i);
    const double chosen = candidate(ctx, i, c);
    for (int k = 0; k < per; ++k) g[i * per + k] = lead(chosen, candidate(ctx, i, k < c ? k : k + 1));
  }
}

bool MinMax::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                          Eigen::Ref<Eigen::VectorXd>) const {
  const int per = candidates_ - 1;
  bool changed = false;
  for (int i = 0; i < outputs_; ++i) {
    const int c = modes[i];
    // The best candidate by value; at a located crossing the two are equal to a tolerance,
    // so one that the crossing says overtook the chosen one is taken first.
    int best = c;
    for (int k = 0; k < per; ++k) {
      const int j = k < c ? k : k + 1;
      if (crossed && crossed[i * per + k] < 0 && (best == c || lead(candidate(ctx, i, j), candidate(ctx, i, best)) > 0))
        best = j;
    }
    if (best == c)
      for (int j = 0; j < candidates_; ++j)
        if (lead(candidate(ctx, i, j), candidate(ctx, i, best)) > 0) best = j;
    changed = changed || best != c;
    modes[i] = best;
  }
  return changed;
}

// dy[i]/d(candidate) = 1 for the chosen one, 0 for the others.
void MinMax::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  if (reduce_) {
    J.dy_du(0, in_[0])(0, ctx.mode(0)) = 1.0;
    return;
  }
  for (int j = 0; j < candidates_; ++j) {
    auto d = J.values(JacobianPart::dy_du(0, in_[static_cast<std::size_t>(j)]));
    for (int i = 0; i < outputs_; ++i) d[i] = ctx.mode(i) == j ? 1.0 : 0.0;
  }
}

BlockType MinMax::type() {
  ParamList<Settings> p;
  p.add(&Settings::function, ParamSpec::string("function", "max", {"min", "max"}, "which one to take"));
  p.add(&Settings::inputs,
        ParamSpec::integer("inputs", 2, "number of inputs; 1: over the elements of u").at_least(1).at_most(256));
  p.add(&Settings::size, ParamSpec::integer("size", 1, "size of each input").at_least(1).at_most(1e6));
  return make_block_type<MinMax>("min_max", "the smallest or largest input, element-wise (events where they cross)",
                                 std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
