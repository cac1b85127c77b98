// band_limited_noise: white noise of power (two-sided PSD) `power` sampled every Ts, as
// Simulink's Band-Limited White Noise: y_k = sqrt(power / Ts) n_k, n_k standard normal,
// held between hits. n_k is a function of (seed, element, k) only (a counter-based
// generator): the same seed gives the same noise in every run, whatever else the diagram
// holds or how often a hit is evaluated.
//   inputs: none; outputs: y (size `size`, or len(power)).
#pragma once
#include "framework/solve/discrete_block.hpp"
#include "framework/core/param_list.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class BandLimitedNoise final : public DiscreteBlock {
 public:
  struct Settings {
    Eigen::VectorXd power;
    long seed;
    Given<int> size;
    Eigen::VectorXd sample_time;
  };
  explicit BandLimitedNoise(const Settings& s);
  static BlockType type();
  // The standard normal number of (seed, element, k).
  static double standard_normal(std::uint64_t seed, std::uint64_t element, std::int64_t k);

 private:
  BandLimitedNoise(const Settings& s, const Eigen::VectorXd& power);
  void step(const Context& ctx, const Eigen::Ref<const Eigen::VectorXd>& xd, const Eigen::Ref<const Eigen::VectorXd>& u,
            Eigen::Ref<Eigen::VectorXd> xd_next, Eigen::Ref<Eigen::VectorXd> y) const override;
  Eigen::VectorXd scale_;
  std::uint64_t seed_;
};

}  // namespace blocksim::blocks
