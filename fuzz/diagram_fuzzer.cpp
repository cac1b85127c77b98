// libFuzzer target: arbitrary bytes through the diagram loader and validator. Whatever the
// input, loading must end in a diagram or an InputError -- never a crash, a hang, a leak
// or undefined behaviour (the target is built with ASan and UBSan).
#include <cstddef>
#include <cstdint>
#include <string>

#include "blocks/standard_blocks.hpp"
#include "framework/diagram_loader.hpp"
#include "framework/run_context.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const blocksim::BlockRegistry registry = [] {
    blocksim::BlockRegistry r;
    blocksim::register_standard_blocks(r);
    return r;
  }();
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    blocksim::LoadedDiagram d = blocksim::load_diagram_text(text, registry, "fuzz.json");
    // A loaded diagram can be evaluated once at its initial state.
    Eigen::VectorXd x(d.diagram->size()), xd(d.diagram->size());
    d.diagram->initial_state(x);
    blocksim::RunContext run(*d.diagram);
    run.rhs(0.0, x.data(), xd.data());
  } catch (const blocksim::InputError&) {
  }
  return 0;
}
