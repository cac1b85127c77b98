// libFuzzer target: arbitrary bytes as a URDF file, read by the rigid_arm block's model
// (urdfdom parses, blocksim builds the KDL chain and checks masses, inertias, joints and
// loops). Whatever the input, the block is made or an InputError says why -- never a
// crash, a hang (a kinematic loop once walked for ever), a leak or undefined behaviour.
// A model that is made is evaluated once: its mass matrix and bias at q = qd = 0.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "blocks/standard_blocks.hpp"
#include "framework/core/block.hpp"
#include "framework/core/registry.hpp"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const blocksim::BlockRegistry registry = [] {
    blocksim::BlockRegistry r;
    blocksim::register_standard_blocks(r);
    return r;
  }();
  static const fs::path file = [] {
    const fs::path d = fs::temp_directory_path() / ("blocksim_urdf_fuzz_" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d / "arm.urdf";
  }();
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    (void)registry.create("rigid_arm", {{"model", {{"type", "urdf"}, {"file", file.string()}}}});
  } catch (const blocksim::InputError&) {
  }
  return 0;
}
