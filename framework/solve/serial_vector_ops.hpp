// Serial N_Vector operations of our own, installed in the operations table SUNDIALS lets a
// vector carry (its documented way to supply vector kernels).
//
// Why: Debian 12's SUNDIALS 6.4.1 libraries are built without optimisation (every local
// variable lives on the stack; see `objdump -d /usr/lib/x86_64-linux-gnu/libsundials_cvode.so.6`).
// Where that costs most on blocksim's paths, an operation is written here, computing what
// SUNDIALS documents element by element in SUNDIALS' own order, so that the results are the
// same to the bit (tests/serial_vector_ops_test.cpp checks it against the library's).
//
// The operations are installed only when blocksim links Debian's libraries
// (BLOCKSIM_SUNDIALS=system): against the optimised build of the same source (the
// default, scripts/build_sundials.sh) the library's own operation costs as much as ours,
// so there they are left out (bench/README, section 11). The kernel linear_combination
// stays either way: the writer thread's dense output (dense_output.hpp) sums with it.
#pragma once

#include <nvector/nvector_serial.h>

namespace blocksim {

// z = sum_i c[i] X[i] (N_VLinearCombination). The dense output (CVodeGetDky, at every
// output time and in the root search) sums the q + 1 Nordsieck vectors with it; without
// fused operations the library does a scale and q linear sums, about 1 100 instructions for
// 10 states and q = 4. Sums in the order ((c0 x0 + c1 x1) + c2 x2) + ..., as
// N_VLinearCombination_Serial does; two vectors or fewer go to the library's own (its linear
// sum has special cases, such as c (x + y) when both coefficients are c, that a plain sum
// would not reproduce).
int serial_linear_combination(int nvec, sunrealtype* c, N_Vector* X, N_Vector z);

// The kernel behind it, on arrays of n values: z = sum_i c[i] X[i], the same sums in the
// same order (3 <= nvec <= kMaxCombined: serial_linear_combination's bits). With two
// vectors and c[1] == 1 it is also the library's (its linear sum's special cases, a = +-1,
// all give c0 x0 + x1): the case of CVODE's dense output at order 1 (dense_output.hpp).
constexpr int kMaxCombined = 16;
void linear_combination(int nvec, const double* c, const double* const* X, double* z, long n);

// Installs the operations above in v's table (vectors cloned from v inherit them).
void use_own_serial_ops(N_Vector v);

}  // namespace blocksim
