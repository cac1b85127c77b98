// libFuzzer target: arbitrary bytes as a sweep spec (JSON), parsed and checked as
// `blocksim sweep --spec` does before any run: axes (values, ranges, affine targets,
// distributions), metrics, samples, seeds, shards. Whatever the input, the spec is read or
// the diagnostics say why -- never a crash, a hang, a leak or undefined behaviour, and no
// axis whose arithmetic overflows to a non-finite value.
#include <cstddef>
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "framework/core/diagnostics.hpp"
#include "framework/sweep/sweep_spec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return 0;
  try {
    blocksim::Diagnostics diags;
    blocksim::SweepSpec spec = blocksim::parse_sweep_spec(j, "fuzz.json", diags);
    if (diags.empty()) blocksim::check_sweep_spec(spec, diags);
  } catch (const blocksim::InputError&) {
  }
  return 0;
}
