// One right-hand-side evaluation allocates nothing on the heap. Counted by interposing the C
// allocator (malloc, calloc, realloc, the aligned forms) for this test binary: operator
// new, std containers and Eigen's temporaries all end there, in this binary and in the
// shared libraries it loads. (Under AddressSanitizer, which owns malloc, the test skips.)
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "blocks/standard_blocks.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/run_context.hpp"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define BLOCKSIM_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define BLOCKSIM_COUNT_MALLOC 0
#endif
#endif
#ifndef BLOCKSIM_COUNT_MALLOC
#define BLOCKSIM_COUNT_MALLOC 1
#endif

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
[[maybe_unused]] void count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if BLOCKSIM_COUNT_MALLOC
// glibc's own entry points, which the interposed functions forward to.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t s) {
  count();
  return __libc_calloc(n, s);
}
void* realloc(void* p, std::size_t n) {
  count();
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  count();
  return __libc_memalign(a, n);
}
void* memalign(std::size_t a, std::size_t n) {
  count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  count();
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;  // ENOMEM
}
void free(void* p) { __libc_free(p); }
}
#endif

namespace blocksim {
namespace {

long allocations_in_rhs(const std::string& diagram_file, int calls) {
  BlockRegistry reg;
  register_standard_blocks(reg);
  LoadedDiagram d = load_diagram(std::string(BLOCKSIM_SOURCE_DIR) + "/" + diagram_file, reg);
  RunContext ctx(*d.diagram);
  Eigen::VectorXd x(d.diagram->size()), xdot(d.diagram->size());
  d.diagram->initial_state(x);
  ctx.rhs(0.0, x.data(), xdot.data());  // warm-up outside the count
  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < calls; ++i) {
    x[0] += 1e-3;
    ctx.rhs(0.01 * i, x.data(), xdot.data());
    ctx.eval_outputs(0.01 * i, x.data());
    ctx.eval_logged(0.01 * i, x.data());
  }
  g_counting = false;
  return g_allocations.load();
}

// The assembled Jacobian (analytic parts and per-block differences alike), after the
// first call built its pattern.
long allocations_in_jacobian(const std::string& diagram_file, int calls) {
  BlockRegistry reg;
  register_standard_blocks(reg);
  LoadedDiagram d = load_diagram(std::string(BLOCKSIM_SOURCE_DIR) + "/" + diagram_file, reg);
  RunContext ctx(*d.diagram);
  Eigen::VectorXd x(d.diagram->size());
  d.diagram->initial_state(x);
  std::vector<double> values(static_cast<std::size_t>(ctx.jacobian_pattern().nnz()));
  std::vector<double> scale(static_cast<std::size_t>(x.size()), 1e-3);
  ctx.jacobian(0.0, x.data(), scale.data(), values.data());  // warm-up outside the count
  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < calls; ++i) {
    x[0] += 1e-3;
    ctx.jacobian(0.01 * i, x.data(), scale.data(), values.data());
  }
  g_counting = false;
  return g_allocations.load();
}

// Sample hits: the mode update that steps discrete blocks and sampled subsystems (their
// inner diagrams' evaluations and RK4 stages), then the right-hand side and the logged
// signals between hits (a sampled subsystem's inner signals), after a first hit.
long allocations_at_hits(const std::string& diagram_file, double ts, int hits) {
  BlockRegistry reg;
  register_standard_blocks(reg);
  LoadedDiagram d = load_diagram(std::string(BLOCKSIM_SOURCE_DIR) + "/" + diagram_file, reg);
  RunContext ctx(*d.diagram);
  Eigen::VectorXd x(d.diagram->size()), xdot(d.diagram->size());
  d.diagram->initial_state(x);
  ctx.update_modes(0.0, x, nullptr);  // warm-up outside the count
  ctx.rhs(0.0, x.data(), xdot.data());
  ctx.eval_logged(0.5 * ts, x.data());
  g_allocations = 0;
  g_counting = true;
  for (int k = 1; k <= hits; ++k) {
    ctx.update_modes(k * ts, x, nullptr);
    ctx.rhs(k * ts, x.data(), xdot.data());
    ctx.eval_logged((k + 0.5) * ts, x.data());
  }
  g_counting = false;
  return g_allocations.load();
}

class RhsAllocation : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!BLOCKSIM_COUNT_MALLOC) GTEST_SKIP() << "the sanitizer owns malloc; counted in the plain build";
  }
};

// Each kind of allocation a block could make by mistake is seen by the counter.
TEST_F(RhsAllocation, CounterSeesNewMallocAndEigenTemporaries) {
  volatile double sink = 0;
  g_allocations = 0;
  g_counting = true;
  auto* v = new std::vector<double>(100);
  g_counting = false;
  delete v;
  EXPECT_GE(g_allocations.load(), 2) << "operator new";

  g_allocations = 0;
  g_counting = true;
  void* p = std::malloc(64);
  g_counting = false;
  std::free(p);
  EXPECT_EQ(g_allocations.load(), 1) << "malloc";

  Eigen::MatrixXd a = Eigen::MatrixXd::Identity(8, 8), b = a;
  g_allocations = 0;
  g_counting = true;
  sink = sink + (a * b).eval()(0, 0);  // an Eigen temporary, as a careless block would make
  g_counting = false;
  EXPECT_GE(g_allocations.load(), 1) << "Eigen temporary";
}

TEST_F(RhsAllocation, GenericBlocksDiagram) {
  EXPECT_EQ(allocations_in_rhs("diagrams/mass_spring_damper_pd.json", 1000), 0);
}

TEST_F(RhsAllocation, PaperFigure5Loop) {
  EXPECT_EQ(allocations_in_rhs("diagrams/fig5_nmpc_estimator49.json", 1000), 0);
  EXPECT_EQ(allocations_in_rhs("diagrams/fig5_nmpc_estimator45.json", 1000), 0);
  EXPECT_EQ(allocations_in_rhs("diagrams/nmpc_general.json", 1000), 0);
  EXPECT_EQ(allocations_in_rhs("diagrams/feedback_linearization.json", 1000), 0);
}

// Expressions run compiled muParser bytecode into a fixed stack: nothing per call.
TEST_F(RhsAllocation, EquationBlocks) {
  EXPECT_EQ(allocations_in_rhs("diagrams/fig5_ode_plant_estimator49.json", 1000), 0);
  EXPECT_EQ(allocations_in_rhs("diagrams/stiff/robertson.json", 1000), 0);
  EXPECT_EQ(allocations_in_rhs("diagrams/stiff/hires.json", 1000), 0);
}

TEST_F(RhsAllocation, FrictionAndEventDiagrams) {
  EXPECT_EQ(allocations_in_rhs("diagrams/fig7_mismatch_estimator49.json", 1000), 0);
  EXPECT_EQ(allocations_in_rhs("diagrams/fig7_mismatch_estimator45.json", 1000), 0);
}

TEST_F(RhsAllocation, UrdfArms) {
  // KDL's solvers, one set per run context, sized once.
  EXPECT_EQ(allocations_in_rhs("diagrams/arm6_nmpc_estimator49.json", 1000), 0);
  EXPECT_EQ(allocations_in_rhs("diagrams/arm6_mismatch_estimator49.json", 1000), 0);
  EXPECT_EQ(allocations_in_rhs("diagrams/arm7_nmpc_estimator49.json", 1000), 0);
  EXPECT_EQ(allocations_in_jacobian("diagrams/arm6_nmpc_estimator49.json", 100), 0);
}

TEST_F(RhsAllocation, SampleHitsOfDiscreteBlocksAndSampledSubsystems) {
  EXPECT_EQ(allocations_at_hits("diagrams/fig5_zoh_torque_estimator49.json", 1e-4, 200), 0);
  EXPECT_EQ(allocations_at_hits("diagrams/fig5_sampled_estimator49.json", 1e-4, 200), 0);
  EXPECT_EQ(allocations_at_hits("diagrams/fig5_sampled_estimator45.json", 1e-4, 200), 0);
}

TEST_F(RhsAllocation, AssembledJacobian) {
  EXPECT_EQ(allocations_in_jacobian("diagrams/fig5_nmpc_estimator49.json", 200), 0);
  EXPECT_EQ(allocations_in_jacobian("diagrams/mass_spring_damper_pd.json", 200), 0);
  EXPECT_EQ(allocations_in_jacobian("diagrams/fig7_mismatch_estimator45.json", 200), 0);
  EXPECT_EQ(allocations_in_jacobian("diagrams/stiff/robertson.json", 200), 0);
  EXPECT_EQ(allocations_in_jacobian("diagrams/nmpc_general.json", 200), 0);
  EXPECT_EQ(allocations_in_jacobian("diagrams/feedback_linearization.json", 200), 0);
}

}  // namespace
}  // namespace blocksim
