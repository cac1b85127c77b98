// The random numbers of a sweep: one stream per (seed, run, axis), so that a run's draws
// depend only on those three numbers. The generator is SplitMix64 (Steele, Lea and Flood,
// "Fast splittable pseudorandom number generators", OOPSLA 2014) and the normal deviates
// come from the Box-Muller transform, both written out here rather than taken from
// <random>: the standard library's distributions differ between implementations, and a
// sweep's summary should not change with the compiler.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

namespace blocksim {

class RandomStream {
 public:
  RandomStream(std::uint64_t seed, std::uint64_t run, std::uint64_t axis)
      : state_(mix(mix(mix(seed) ^ run) ^ (axis + 0x632be59bd9b4e019ULL))) {}

  std::uint64_t next() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return mix(state_);
  }
  // Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // Standard normal (Box-Muller; one deviate per two uniforms).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]: log stays finite
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

  // The SplitMix64 output function (a bijection of 64-bit words).
  static std::uint64_t mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

 private:
  std::uint64_t state_;
};

}  // namespace blocksim
