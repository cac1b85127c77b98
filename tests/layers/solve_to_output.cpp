// A probe of the layer rule (tests/CMakeLists.txt, "Layers"): compiled as a source of
// the solve layer, which must not see the output layer above it.
#include "framework/output/results_folder.hpp"
