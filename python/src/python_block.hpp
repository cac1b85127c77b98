// A block written in Python (a subclass of blocksim.Block): its ports, states and zero
// crossings come from the declarations its __init__ made, and every evaluation calls its
// methods under the GIL with numpy views of the engine's memory (valid during the call).
// A Python exception ends the run as a SimulationError carrying the traceback.
#pragma once

#include <pybind11/pybind11.h>

#include <string>

#include "framework/core/block.hpp"

namespace blocksim::python {

class PythonBlock final : public Block {
 public:
  // `instance` is the Python block, made with its parameters; `type` names it in messages.
  PythonBlock(pybind11::object instance, std::string type);
  ~PythonBlock() override;

  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  const std::string& type_name() const { return type_; }

 private:
  // Calls method(t, x, u) and copies its result (one array of `out.size()`, or the
  // `pick`-th of a sequence when pick >= 0) into `out`.
  void call(const char* method, const Context& ctx, int pick, Eigen::Ref<Eigen::VectorXd> out) const;
  // The inputs as the tuple of borrowed read-only arrays the Python methods receive (under the GIL).
  pybind11::tuple inputs_of(const Context& ctx) const;

  pybind11::object self_;
  std::string type_;
};

}  // namespace blocksim::python
