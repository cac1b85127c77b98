// A probe of the layer rule (tests/CMakeLists.txt, "Layers"): compiled as a source of
// the sweep layer, which sees the loader below it.
#include "framework/loader/diagram_loader.hpp"
