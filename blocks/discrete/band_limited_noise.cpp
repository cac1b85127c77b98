#include "blocks/discrete/band_limited_noise.hpp"

#include <climits>
#include <cmath>
#include <numbers>

namespace blocksim::blocks {

namespace {
// SplitMix64's finalizer: a bijection of 64-bit words that mixes every bit.
std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
// A double in (0, 1) from the top 53 bits.
double open_unit(std::uint64_t z) { return (static_cast<double>(z >> 11) + 0.5) * 0x1.0p-53; }
}  // namespace

double BandLimitedNoise::standard_normal(std::uint64_t seed, std::uint64_t element, std::int64_t k) {
  const std::uint64_t key = mix(mix(seed) ^ mix(element + 0x632be59bd9b4e019ULL)) ^ static_cast<std::uint64_t>(k);
  const double u1 = open_unit(mix(key)), u2 = open_unit(mix(key ^ 0xd1b54a32d192ed03ULL));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);  // Box-Muller
}

namespace {
Eigen::VectorXd sized_power(const BandLimitedNoise::Settings& s) {
  for (Eigen::Index i = 0; i < s.power.size(); ++i)
    if (!(s.power[i] >= 0))
      reject(s.power, "[" + std::to_string(i) + "] = " + fmt_number(s.power[i]) + " must be >= 0");
  return sized_initial(s.power, s.size);
}
}  // namespace

BandLimitedNoise::BandLimitedNoise(const Settings& s) : BandLimitedNoise(s, sized_power(s)) {}

BandLimitedNoise::BandLimitedNoise(const Settings& s, const Eigen::VectorXd& power)
    : DiscreteBlock(sample_time_of(s.sample_time), std::vector<Port>{}, {{"y", static_cast<int>(power.size()), "size"}},
                    Eigen::VectorXd::Zero(power.size()), Eigen::VectorXd()),
      scale_((power / sample_time().period).cwiseSqrt()),
      seed_(static_cast<std::uint64_t>(s.seed)) {}

void BandLimitedNoise::step(const Context& ctx, const Eigen::Ref<const Eigen::VectorXd>&,
                            const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::VectorXd>,
                            Eigen::Ref<Eigen::VectorXd> y) const {
  const long k = sample_time().hit_index(ctx.time());
  for (Eigen::Index i = 0; i < y.size(); ++i)
    y[i] = scale_[i] * standard_normal(seed_, static_cast<std::uint64_t>(i), k);
}

BlockType BandLimitedNoise::type() {
  ParamList<Settings> p;
  p.add(&Settings::power, ParamSpec::vector("power", 0.1, "noise power (height of the PSD; number or vector)"));
  p.add(&Settings::seed, ParamSpec::integer("seed", 0, "the noise's seed: the same seed, the same noise"));
  p.add(&Settings::size, signal_size_param());
  p.add(&Settings::sample_time, sample_time_param());
  return make_block_type<BandLimitedNoise>(
      "band_limited_noise", "seeded white noise of a given power, sampled every Ts and held (sensor noise)",
      std::move(p), BlockRole::source);
}

}  // namespace blocksim::blocks
