// A probe of the layer rule (tests/CMakeLists.txt, "Layers"): compiled as a source of
// the core layer, which sees its own headers.
#include "framework/core/registry.hpp"
