// A probe of the layer rule (tests/CMakeLists.txt, "Layers"): compiled as a source of
// the blocks layer, which must not see the loader (blocks are built from parameters, not files).
#include "framework/loader/diagram_loader.hpp"
