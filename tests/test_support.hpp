// Helpers shared by the tests: a registry with every built-in block, diagrams from text.
#pragma once

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/LU>

#include <filesystem>
#include <fstream>
#include <string>

#include "blocks/arm/model/two_link_model.hpp"
#include "blocks/standard_blocks.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim::testing {

inline const BlockRegistry& registry() {
  static const BlockRegistry r = [] {
    BlockRegistry reg;
    register_standard_blocks(reg);
    return reg;
  }();
  return r;
}

// Tests edit copies of the shipped diagrams, whose subsystems are in the source tree.
inline LoadOptions source_tree_includes() {
  LoadOptions o;
  o.include_paths.emplace_back(BLOCKSIM_SOURCE_DIR);
  return o;
}

inline LoadedDiagram load_text(const std::string& text) {
  return load_diagram_text(text, registry(), "test.json", source_tree_includes());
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

// Runs `f`, which must throw InputError whose message holds every fragment (the parameter
// it names and what is wrong with it): a check that passes on *any* input error would not
// tell one problem from another.
template <class F>
void expect_input_error(F&& f, const std::vector<std::string>& fragments) {
  try {
    f();
    ADD_FAILURE() << "no InputError thrown; expected one mentioning " << ::testing::PrintToString(fragments);
  } catch (const InputError& e) {
    for (const auto& frag : fragments) EXPECT_THAT(e.what(), ::testing::HasSubstr(frag));
  }
}

inline std::string dump(const Diagnostics& d) { return d.to_string("test.json"); }

inline SimulationResult run_text(const std::string& text) {
  LoadedDiagram d = load_text(text);
  return simulate(*d.diagram, d.spec.simulation);
}

inline std::string source_path(const std::string& rel) { return std::string(BLOCKSIM_SOURCE_DIR) + "/" + rel; }

}  // namespace blocksim::testing

namespace blocksim::testing {

// Evaluates one block on its own: inputs given as vectors, state as a vector.
class BlockHarness {
 public:
  explicit BlockHarness(const Block& b) : b_(b), inputs_(static_cast<std::size_t>(b.num_inputs())) {
    slots_.resize(inputs_.size());
    for (int i = 0; i < b.num_inputs(); ++i) set_input(i, Eigen::VectorXd::Zero(b.input_port(i).size));
    x_ = b.initial_state();
    modes_ = b.initial_modes();
    for (int i = 0; i < b.num_scratch(); ++i) {
      scratch_.push_back(b.make_scratch(i));
      scratch_ptrs_.push_back(scratch_.back().get());
    }
  }
  // Lets the block choose its modes for the current inputs and state (as the engine does
  // at a start); returns whether they changed.
  bool settle_modes(double t = 0.0) {
    if (b_.num_modes() == 0) return false;
    std::vector<int> none(static_cast<std::size_t>(b_.num_zero_crossings() + 1), 0);
    Eigen::VectorXi m = modes_;
    const bool changed = b_.update_modes(ctx(t), none.data(), m, x_);
    modes_ = m;
    return changed;
  }
  const Eigen::VectorXi& modes() const { return modes_; }
  void set_input(int i, const Eigen::VectorXd& v) {
    inputs_[static_cast<std::size_t>(i)] = v;
    slots_[static_cast<std::size_t>(i)] = {inputs_[static_cast<std::size_t>(i)].data(), static_cast<int>(v.size())};
  }
  void set_input(const std::string& name, const Eigen::VectorXd& v) {
    const int i = b_.find_input(name);
    if (i < 0) throw std::invalid_argument("no input " + name);
    set_input(i, v);
  }
  void set_state(const Eigen::VectorXd& x) { x_ = x; }
  Eigen::VectorXd output(const std::string& port, double t = 0.0) const {
    const int p = b_.find_output(port);
    if (p < 0) throw std::invalid_argument("no output " + port);
    Eigen::VectorXd y(b_.output_port(p).size);
    b_.calc_output(p, ctx(t), y);
    return y;
  }
  Eigen::VectorXd derivatives(double t = 0.0) const {
    Eigen::VectorXd xd(b_.num_states());
    b_.calc_derivatives(ctx(t), xd);
    return xd;
  }

 private:
  Context ctx(double t) const {
    return Context(t, x_.data(), static_cast<int>(x_.size()), slots_.data(), modes_.data(),
                   static_cast<int>(modes_.size()), scratch_ptrs_.data());
  }
  const Block& b_;
  std::vector<Eigen::VectorXd> inputs_;
  std::vector<InputSlot> slots_;
  Eigen::VectorXd x_;
  Eigen::VectorXi modes_;
  std::vector<std::unique_ptr<ScratchBase>> scratch_;  // this harness's run memory
  std::vector<ScratchBase*> scratch_ptrs_;
};

// Reads a diagram file as JSON (tests edit copies of the shipped diagrams).
// Subsystem paths are made absolute, so that the diagram can be run from text anywhere.
inline nlohmann::json read_json(const std::string& rel) {
  std::ifstream in(source_path(rel));
  nlohmann::json d = nlohmann::json::parse(in);
  const std::string dir = std::filesystem::path(source_path(rel)).parent_path().string();
  for (auto& b : d["blocks"])
    if (b.contains("subsystem") && b["subsystem"].get<std::string>()[0] != '/')
      b["subsystem"] = dir + "/" + b["subsystem"].get<std::string>();
  return d;
}

// Makes `from` the only source of input `to` (replacing or adding the connection).
inline void rewire(nlohmann::json& d, const std::string& to, const std::string& from) {
  auto& conns = d["connections"];
  for (auto& c : conns) {
    if (c["to"].is_string() && c["to"] == to) c["to"] = nlohmann::json::array();
    if (c["to"].is_array()) {
      auto& arr = c["to"];
      for (std::size_t i = arr.size(); i-- > 0;)
        if (arr[i] == to) arr.erase(i);
    }
  }
  nlohmann::json kept = nlohmann::json::array();
  for (auto& c : conns)
    if (!(c["to"].is_array() && c["to"].empty())) kept.push_back(c);
  kept.push_back({{"from", from}, {"to", to}});
  d["connections"] = kept;
}

// Value of column `name` at the last row whose time is <= t.
inline double value_at(const SimulationResult& r, const std::string& name, double t) {
  const int c = r.column(name);
  if (c < 0) throw std::invalid_argument("no column " + name);
  std::size_t row = 0;
  for (std::size_t i = 0; i < r.rows() && r.times[i] <= t + 1e-12; ++i) row = i;
  return r.at(row, static_cast<std::size_t>(c));
}

// D0(q)^-1 of the nominal two-link arm.
inline Eigen::Matrix2d nominal_dinv(const Eigen::Vector2d& q) {
  const model::TwoLinkModel m{model::TwoLinkParams{}};
  Eigen::MatrixXd D(2, 2);
  m.inertia(q, D);
  return D.inverse();
}

inline SimulationResult run_json(const nlohmann::json& d) { return run_text(d.dump()); }

}  // namespace blocksim::testing
