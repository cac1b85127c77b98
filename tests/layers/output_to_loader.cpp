// A probe of the layer rule (tests/CMakeLists.txt, "Layers"): compiled as a source of
// the output layer, which must not see the loader above it.
#include "framework/loader/diagram_loader.hpp"
