// A probe of the layer rule (tests/CMakeLists.txt, "Layers"): compiled as a source of
// the blocks layer, which sees the solve layer below it.
#include "framework/solve/discrete_block.hpp"
