// The benchmark sections, one file each (bench/README.md has their results):
//  1. engine overhead: figure 5 through the engine against a hand-written monolithic RHS;
//  2. scaling with diagram size: a chain of N gain blocks;
//  3. scaling with solver work: BDF at rtol 1e-4 ... 1e-10, and N switching times;
//  4. results that stream: HDF5 against logging off and the hand-written loop, CSV
//     formatting, whole `blocksim run` processes and their peak memory;
//  5. sweeps: --jobs 2 against --jobs 1, and the cost per run outside integration;
//  6. equations in the diagram: an `ode` plant against the C++ two_link_arm;
//  7. Jacobians: differenced, assembled dense, assembled with KLU;
//  8. where figures 5 and 7 spend their time;
//  9. arms from URDF against n;
// 10. discrete time: figure 5 with the torque held every Ts;
// 11. the solver at full speed: the optimised SUNDIALS build's targets;
// 12. loading against the size of its input (constants, log entries, subsystem instances).
#pragma once

#include <string>

namespace blocksim {
class BlockRegistry;
}

namespace blocksim::bench {

void engine_overhead(const BlockRegistry& reg, int reps);
void chain_scaling(const BlockRegistry& reg, bool quick);
void tolerance_scaling(const BlockRegistry& reg);
void switching_scaling(const BlockRegistry& reg, bool quick);
void results_streaming(const BlockRegistry& reg, bool quick);
void sweeps(const BlockRegistry& reg, bool quick);
void equations_in_the_diagram(const BlockRegistry& reg, bool quick);
void jacobians(const BlockRegistry& reg, bool quick);
void time_shares(const BlockRegistry& reg, bool quick);
void arms_against_n(const BlockRegistry& reg, bool quick);
void sampled_loops(const BlockRegistry& reg, bool quick);
void solver_at_full_speed(const BlockRegistry& reg, bool quick, const std::string& baseline);
void loading_scales(const BlockRegistry& reg, bool quick);

}  // namespace blocksim::bench
