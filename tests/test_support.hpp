// Helpers shared by the tests: a registry with every built-in block, diagrams from text.
#pragma once

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "blocks/standard_blocks.hpp"
#include "framework/diagram_loader.hpp"
#include "framework/simulator.hpp"

namespace blocksim::testing {

inline const BlockRegistry& registry() {
  static const BlockRegistry r = [] {
    BlockRegistry reg;
    register_standard_blocks(reg);
    return reg;
  }();
  return r;
}

inline LoadedDiagram load_text(const std::string& text) {
  return load_diagram_text(text, registry(), "test.json");
}

// The diagnostics a bad diagram produces (fails the test if it loads).
inline Diagnostics problems(const std::string& text) {
  try {
    load_text(text);
  } catch (const InputError& e) {
    return e.diagnostics();
  }
  ADD_FAILURE() << "diagram loaded but should not have:\n" << text;
  return {};
}

// True when some diagnostic has this path and its message contains `needle`.
inline bool has_problem(const Diagnostics& d, const std::string& path, const std::string& needle) {
  for (const auto& item : d.items())
    if (item.path == path && item.message.find(needle) != std::string::npos) return true;
  return false;
}

inline std::string dump(const Diagnostics& d) { return d.to_string("test.json"); }

inline SimulationResult run_text(const std::string& text) {
  LoadedDiagram d = load_text(text);
  return simulate(*d.diagram, d.spec.simulation);
}

inline std::string source_path(const std::string& rel) {
  return std::string(BLOCKSIM_SOURCE_DIR) + "/" + rel;
}

}  // namespace blocksim::testing
