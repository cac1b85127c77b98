// The serial vector operations blocksim installs in SUNDIALS' vectors give the same bits as
// the library's own (framework/solve/serial_vector_ops.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include <sundials/sundials_context.h>

#include "framework/solve/serial_vector_ops.hpp"

namespace blocksim {
namespace {

class SerialVectorOps : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_EQ(SUNContext_Create(nullptr, &ctx_), 0); }
  void TearDown() override {
    for (N_Vector v : made_) N_VDestroy(v);
    SUNContext_Free(&ctx_);
  }
  N_Vector vec(sunindextype n) {
    made_.push_back(N_VNew_Serial(n, ctx_));
    return made_.back();
  }
  static bool same_bits(N_Vector a, N_Vector b) {
    return NV_LENGTH_S(a) == NV_LENGTH_S(b) &&
           std::memcmp(NV_DATA_S(a), NV_DATA_S(b), sizeof(double) * static_cast<std::size_t>(NV_LENGTH_S(a))) == 0;
  }
  SUNContext ctx_ = nullptr;
  std::vector<N_Vector> made_;
};

// Every count of vectors, lengths around the vector width, and the three cases of the
// operation (z apart from X[0]; z is X[0] with c0 = 1; z is X[0] with another c0), on
// values of mixed signs and magnitudes (where the order of a sum changes its rounding).
TEST_F(SerialVectorOps, LinearCombinationHasTheLibrarysBits) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mant(-1.0, 1.0);
  std::uniform_int_distribution<int> expo(-30, 30);
  auto value = [&] { return std::ldexp(mant(rng), expo(rng)); };
  int compared = 0;
  for (sunindextype n : {1, 3, 10, 17, 64}) {
    for (int nvec = 1; nvec <= 7; ++nvec) {
      for (int alias = 0; alias < 3; ++alias) {
        std::vector<N_Vector> X;
        std::vector<double> c;
        for (int i = 0; i < nvec; ++i) {
          X.push_back(vec(n));
          for (sunindextype j = 0; j < n; ++j) NV_DATA_S(X.back())[j] = value();
          c.push_back(i == 0 && alias == 1 ? 1.0 : value());
        }
        // Three copies of the inputs: ours, the library's fused kernel, its generic path.
        N_Vector z_own = vec(n), z_lib = vec(n), z_gen = vec(n);
        std::vector<N_Vector> X_own = X, X_lib = X, X_gen = X;
        if (alias > 0) {
          N_VScale(1.0, X[0], z_own), N_VScale(1.0, X[0], z_lib), N_VScale(1.0, X[0], z_gen);
          X_own[0] = z_own, X_lib[0] = z_lib, X_gen[0] = z_gen;
        }
        ASSERT_EQ(serial_linear_combination(nvec, c.data(), X_own.data(), z_own), 0);
        ASSERT_EQ(N_VLinearCombination_Serial(nvec, c.data(), X_lib.data(), z_lib), 0);
        // Without fused operations (SUNDIALS' default, what CVODE did before): a scale and
        // nvec - 1 linear sums.
        ASSERT_EQ(N_VLinearCombination(nvec, c.data(), X_gen.data(), z_gen), 0);
        EXPECT_TRUE(same_bits(z_own, z_lib)) << "n = " << n << ", nvec = " << nvec << ", case " << alias;
        EXPECT_TRUE(same_bits(z_own, z_gen)) << "n = " << n << ", nvec = " << nvec << ", case " << alias;
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 5 * 7 * 3);
}

// A vector given our operations passes them to its clones (CVODE clones its Nordsieck
// array and work vectors from the state vector it is given).
TEST_F(SerialVectorOps, ClonesInheritTheOperations) {
  N_Vector v = vec(4);
  ASSERT_NE(v->ops->nvlinearcombination, &serial_linear_combination);
  use_own_serial_ops(v);
  N_Vector w = N_VClone(v);
  made_.push_back(w);
  EXPECT_EQ(w->ops->nvlinearcombination, &serial_linear_combination);
}

}  // namespace
}  // namespace blocksim
