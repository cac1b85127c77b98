// One right-hand-side evaluation allocates nothing on the heap: counted by replacing the
// global operator new for this test binary.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "blocks/standard_blocks.hpp"
#include "framework/diagram_loader.hpp"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
}  // namespace

void* operator new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace blocksim {
namespace {

long allocations_in_rhs(const std::string& diagram_file, int calls) {
  BlockRegistry reg;
  register_standard_blocks(reg);
  LoadedDiagram d = load_diagram(std::string(BLOCKSIM_SOURCE_DIR) + "/" + diagram_file, reg);
  Eigen::VectorXd x(d.diagram->size()), xdot(d.diagram->size());
  d.diagram->initial_state(x);
  d.diagram->rhs(0.0, x.data(), xdot.data());  // warm-up outside the count
  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < calls; ++i) {
    x[0] += 1e-3;
    d.diagram->rhs(0.01 * i, x.data(), xdot.data());
    d.diagram->eval_outputs(0.01 * i, x.data());
    d.diagram->eval_logged(0.01 * i, x.data());
  }
  g_counting = false;
  return g_allocations.load();
}

TEST(RhsAllocation, CounterSeesAllocations) {
  // The counter itself works: a vector allocation while counting is seen.
  g_allocations = 0;
  g_counting = true;
  auto* v = new std::vector<double>(100);
  g_counting = false;
  delete v;
  EXPECT_GE(g_allocations.load(), 2);
}

TEST(RhsAllocation, GenericBlocksDiagram) {
  EXPECT_EQ(allocations_in_rhs("diagrams/mass_spring_damper_pd.json", 1000), 0);
}

}  // namespace
}  // namespace blocksim

namespace blocksim {
namespace {
TEST(RhsAllocation, PaperFigure5Loop) {
  EXPECT_EQ(allocations_in_rhs("diagrams/fig5_nmpc_estimator49.json", 1000), 0);
  EXPECT_EQ(allocations_in_rhs("diagrams/fig5_nmpc_estimator45.json", 1000), 0);
  EXPECT_EQ(allocations_in_rhs("diagrams/nmpc_general.json", 1000), 0);
  EXPECT_EQ(allocations_in_rhs("diagrams/feedback_linearization.json", 1000), 0);
}
}  // namespace
}  // namespace blocksim
