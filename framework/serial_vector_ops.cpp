#include "framework/serial_vector_ops.hpp"

namespace blocksim {

int serial_linear_combination(int nvec, sunrealtype* c, N_Vector* X, N_Vector z) {
  if (nvec < 3) return N_VLinearCombination_Serial(nvec, c, X, z);
  const sunindextype n = NV_LENGTH_S(z);
  double* zd = NV_DATA_S(z);
  const double* x0 = NV_DATA_S(X[0]);
  if (x0 != zd) {
    for (sunindextype j = 0; j < n; ++j) zd[j] = c[0] * x0[j];
  } else if (c[0] != 1.0) {
    for (sunindextype j = 0; j < n; ++j) zd[j] *= c[0];
  }
  for (int i = 1; i < nvec; ++i) {
    const double* __restrict xi = NV_DATA_S(X[i]);
    const double ci = c[i];
    for (sunindextype j = 0; j < n; ++j) zd[j] += ci * xi[j];
  }
  return 0;
}

void use_own_serial_ops(N_Vector v) { v->ops->nvlinearcombination = &serial_linear_combination; }

}  // namespace blocksim
