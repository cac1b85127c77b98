// blocksim benchmarks (bench/README.md): a plain timing program whose every figure is a
// ratio or a count measured in the same run. One file per section (bench/sNN_*.cpp).
// Usage: blocksim_bench [--quick] [--section N] [--baseline PATH/TO/blocksim]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "bench/sections.hpp"
#include "blocks/standard_blocks.hpp"

using namespace blocksim;
using namespace blocksim::bench;

int main(int argc, char** argv) {
  bool quick = false;
  int only = 0;          // --section N runs section N alone
  std::string baseline;  // --baseline: a blocksim built against Debian's SUNDIALS (section 11)
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0)
      quick = true;
    else if (std::strcmp(argv[i], "--section") == 0 && i + 1 < argc)
      only = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--baseline") == 0 && i + 1 < argc)
      baseline = argv[++i];
    else {
      std::fprintf(stderr, "usage: blocksim_bench [--quick] [--section 1-12] [--baseline PATH/TO/blocksim]\n");
      return 2;
    }
  }
  std::printf("SUNDIALS: %s\n\n", BLOCKSIM_SUNDIALS_USED);
  BlockRegistry reg;
  register_standard_blocks(reg);
  if (!only || only == 1) engine_overhead(reg, quick ? 3 : 15);
  if (!only || only == 2) chain_scaling(reg, quick);
  if (!only || only == 3) {
    tolerance_scaling(reg);
    switching_scaling(reg, quick);
  }
  if (!only || only == 4) results_streaming(reg, quick);
  if (!only || only == 5) sweeps(reg, quick);
  if (!only || only == 6) equations_in_the_diagram(reg, quick);
  if (!only || only == 7) jacobians(reg, quick);
  if (!only || only == 8) time_shares(reg, quick);
  if (!only || only == 9) arms_against_n(reg, quick);
  if (!only || only == 10) sampled_loops(reg, quick);
  if (!only || only == 11) solver_at_full_speed(reg, quick, baseline);
  if (!only || only == 12) loading_scales(reg, quick);
  return 0;
}
