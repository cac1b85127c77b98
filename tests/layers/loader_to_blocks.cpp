// A probe of the layer rule (tests/CMakeLists.txt, "Layers"): compiled as a source of
// the loader layer, which must not see the block library (it knows blocks through the registry).
#include "blocks/standard_blocks.hpp"
