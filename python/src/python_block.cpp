#include "python_block.hpp"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "framework/core/diagnostics.hpp"

namespace py = pybind11;

namespace blocksim::python {

namespace {

// A read-only array over engine memory that lives only for the call (no owner: the capsule,
// which stops numpy from copying, frees nothing; it needs a pointer that is never null).
py::array borrowed(const double* data, Eigen::Index n) {
  static const char anchor = 0;
  py::capsule none(&anchor, [](void*) {});
  py::array a(py::dtype::of<double>(), {static_cast<py::ssize_t>(n)}, {static_cast<py::ssize_t>(sizeof(double))}, data,
              none);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

std::string traceback(py::error_already_set& e) {
  try {
    py::object lines = py::module_::import("traceback").attr("format_exception")(e.type(), e.value(), e.trace());
    return py::str("").attr("join")(lines).cast<std::string>();
  } catch (...) {
    return e.what();
  }
}

}  // namespace

PythonBlock::PythonBlock(py::object instance, std::string type) : self_(std::move(instance)), type_(std::move(type)) {
  for (py::handle in : self_.attr("_inputs"))
    declare_input(in[py::int_(0)].cast<std::string>(), in[py::int_(1)].cast<int>(), "", in[py::int_(2)].cast<bool>());
  for (py::handle out : self_.attr("_outputs"))
    declare_output(out[py::int_(0)].cast<std::string>(), out[py::int_(1)].cast<int>(),
                   out[py::int_(2)].cast<bool>() ? Feedthrough::all() : Feedthrough::none());
  const auto x0 = self_.attr("_x0").cast<std::vector<double>>();
  declare_state(Eigen::Map<const Eigen::VectorXd>(x0.data(), static_cast<Eigen::Index>(x0.size())));
  declare_zero_crossings(self_.attr("_zero_crossings").cast<std::vector<std::string>>());
  const auto m0 = self_.attr("_modes").cast<std::vector<int>>();
  if (!m0.empty()) declare_modes(Eigen::Map<const Eigen::VectorXi>(m0.data(), static_cast<Eigen::Index>(m0.size())));
}

PythonBlock::~PythonBlock() {
  py::gil_scoped_acquire gil;  // the Python object is released under the GIL
  self_ = py::object();
}

py::tuple PythonBlock::inputs_of(const Context& ctx) const {
  py::tuple u(num_inputs());
  for (int i = 0; i < num_inputs(); ++i) {
    const auto v = ctx.input(i);
    u[static_cast<std::size_t>(i)] = borrowed(v.data(), v.size());
  }
  return u;
}

void PythonBlock::call(const char* method, const Context& ctx, int pick, Eigen::Ref<Eigen::VectorXd> out) const {
  py::gil_scoped_acquire gil;
  try {
    const py::tuple u = inputs_of(ctx);
    if (num_modes() > 0) {  // the context's modes, as self.modes
      py::list m(num_modes());
      for (int i = 0; i < num_modes(); ++i) m[static_cast<std::size_t>(i)] = ctx.mode(i);
      self_.attr("modes") = m;
    }
    const auto x = ctx.state();
    py::object r = self_.attr(method)(ctx.time(), borrowed(x.data(), x.size()), u);
    if (pick >= 0 && (py::isinstance<py::tuple>(r) || py::isinstance<py::list>(r))) r = r[py::int_(pick)];
    const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(r);
    if (!a || a.size() != out.size())
      throw SimulationError("Python block " + type_ + ": " + method + "() returned " +
                            std::string(py::str(py::repr(r))).substr(0, 200) + ", expected " +
                            std::to_string(out.size()) + " number(s)" +
                            (pick >= 0 && num_outputs() > 1 ? " for output " + output_port(pick).name : ""));
    std::copy(a.data(), a.data() + a.size(), out.data());
  } catch (py::error_already_set& e) {
    throw SimulationError("Python block " + type_ + ": " + method + "() raised:\n" + traceback(e));
  }
}

void PythonBlock::calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  call("output", ctx, num_outputs() > 1 ? port : -1, y);  // several ports: one array each
}

void PythonBlock::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  if (num_states() > 0) call("derivatives", ctx, -1, xdot);
}

// update_modes(t, x, u, crossed, modes) returns the new modes (a sequence) or None for no
// change; it may return (modes, x) to reset its states too.
bool PythonBlock::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                               Eigen::Ref<Eigen::VectorXd> x) const {
  if (num_modes() == 0) return false;
  py::gil_scoped_acquire gil;
  try {
    const py::tuple u = inputs_of(ctx);
    std::vector<int> c(static_cast<std::size_t>(num_zero_crossings()), 0);
    if (crossed) std::copy(crossed, crossed + num_zero_crossings(), c.begin());
    std::vector<int> now(modes.data(), modes.data() + modes.size());
    py::object r = self_.attr("update_modes")(ctx.time(), borrowed(x.data(), x.size()), u, c, now);
    if (r.is_none()) return false;
    py::object new_x = py::none();
    if (py::isinstance<py::tuple>(r) && py::len(r) == 2) {
      new_x = r[py::int_(1)];
      r = r[py::int_(0)];
    }
    const auto m = r.cast<std::vector<int>>();
    if (static_cast<Eigen::Index>(m.size()) != modes.size())
      throw SimulationError("Python block " + type_ + ": update_modes() returned " + std::to_string(m.size()) +
                            " modes, expected " + std::to_string(modes.size()));
    bool changed = false;
    for (std::size_t i = 0; i < m.size(); ++i) {
      changed = changed || modes[static_cast<Eigen::Index>(i)] != m[i];
      modes[static_cast<Eigen::Index>(i)] = m[i];
    }
    if (!new_x.is_none()) {
      const auto v = new_x.cast<std::vector<double>>();
      if (static_cast<Eigen::Index>(v.size()) != x.size())
        throw SimulationError("Python block " + type_ + ": update_modes() returned a state of " +
                              std::to_string(v.size()) + ", expected " + std::to_string(x.size()));
      for (std::size_t i = 0; i < v.size(); ++i) {
        changed = changed || x[static_cast<Eigen::Index>(i)] != v[i];
        x[static_cast<Eigen::Index>(i)] = v[i];
      }
    }
    return changed;
  } catch (py::error_already_set& e) {
    throw SimulationError("Python block " + type_ + ": update_modes() raised:\n" + traceback(e));
  } catch (py::cast_error& e) {
    throw SimulationError("Python block " + type_ + ": update_modes() must return the modes (a list of int), " +
                          "(modes, x) or None: " + e.what());
  }
}

void PythonBlock::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  if (num_zero_crossings() > 0) call("zero_crossings", ctx, -1, g);
}

}  // namespace blocksim::python
