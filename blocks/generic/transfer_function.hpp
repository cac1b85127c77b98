// transfer_function: y = (b0 s^m + ... + bm) / (a0 s^n + ... + an) u, proper (m <= n),
// realized in controllable canonical form with zero initial state.
//   inputs: u (size 1); outputs: y (size 1), direct feedthrough only when m = n.
//   params: num [b0 ... bm], den [a0 ... an] (descending powers of s, a0 != 0, n >= 1).
#pragma once
#include "blocks/generic/state_space.hpp"

namespace blocksim::blocks {

// The controllable canonical realization of num / den (descending powers, of s or of z):
// x' (or x_(k+1)) = A x + B u, y = C x + D u with A the companion matrix of den. Rejects an
// improper ratio, a leading zero of den and a den of degree 0 at their parameters.
struct Realization {
  Eigen::MatrixXd A, B, C, D;
};
Realization realize_transfer_function(const Eigen::VectorXd& num, const Eigen::VectorXd& den);

class TransferFunction final : public StateSpace {
 public:
  struct Settings {
    Eigen::VectorXd num, den;
  };
  explicit TransferFunction(const Settings& s);
  static BlockType type();

 private:
  static StateSpace::Settings state_space(const Settings& s);
};

}  // namespace blocksim::blocks
