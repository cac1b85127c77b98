// A probe of the layer rule (tests/CMakeLists.txt, "Layers"): compiled as a source of
// the core layer, which must not see the solve layer above it.
#include "framework/solve/simulator.hpp"
