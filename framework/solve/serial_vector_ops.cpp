#include "framework/solve/serial_vector_ops.hpp"

namespace blocksim {

namespace {

// z[j] = c0 x0[j] + c1 x1[j] + ... summed left to right, element by element: the sums of
// the library's kernel (which adds one vector at a time into z) in the same order, so
// the same bits, with each element's sum kept in a register instead of z being loaded
// and stored once per vector. X[0] may be z (read before written, element by element);
// the others are not (SUNDIALS' contract for the operation).
template <int NV>
void combine(const double* c, const double* const* X, double* z, long n) {
  double cc[NV];
  const double* x[NV];
  for (int i = 0; i < NV; ++i) cc[i] = c[i], x[i] = X[i];
  for (long j = 0; j < n; ++j) {
    double acc = cc[0] * x[0][j];
    for (int i = 1; i < NV; ++i) acc += cc[i] * x[i][j];
    z[j] = acc;
  }
}

}  // namespace

void linear_combination(int nvec, const double* c, const double* const* X, double* z, long n) {
  // CVODE's dense output combines q + 1 <= 6 vectors (BDF's orders 1 to 5).
  switch (nvec) {
    case 2:
      combine<2>(c, X, z, n);
      return;
    case 3:
      combine<3>(c, X, z, n);
      return;
    case 4:
      combine<4>(c, X, z, n);
      return;
    case 5:
      combine<5>(c, X, z, n);
      return;
    case 6:
      combine<6>(c, X, z, n);
      return;
    default:
      break;
  }
  const double* x0 = X[0];
  if (x0 != z) {
    for (long j = 0; j < n; ++j) z[j] = c[0] * x0[j];
  } else if (c[0] != 1.0) {
    for (long j = 0; j < n; ++j) z[j] *= c[0];
  }
  for (int i = 1; i < nvec; ++i) {
    const double* __restrict xi = X[i];
    const double ci = c[i];
    for (long j = 0; j < n; ++j) z[j] += ci * xi[j];
  }
}

int serial_linear_combination(int nvec, sunrealtype* c, N_Vector* X, N_Vector z) {
  if (nvec < 3) return N_VLinearCombination_Serial(nvec, c, X, z);
  const double* x[kMaxCombined];
  if (nvec > kMaxCombined) return N_VLinearCombination_Serial(nvec, c, X, z);
  for (int i = 0; i < nvec; ++i) x[i] = NV_DATA_S(X[i]);
  linear_combination(nvec, c, x, NV_DATA_S(z), NV_LENGTH_S(z));
  return 0;
}

void use_own_serial_ops(N_Vector v) { v->ops->nvlinearcombination = &serial_linear_combination; }

}  // namespace blocksim
