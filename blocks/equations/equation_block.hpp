// EquationBlock: a block whose maths are written in the diagram (the `expression` and `ode`
// block types; see blocks/equations/expression.hpp and blocks/equations/ode.hpp for the JSON).
//
// Names an expression reads:
//   t                      time
//   q[0] ... q[n-1]        elements of input q (size n); an input of size 1 also as `q`
//   y[0] ...               elements of state y (ode); a state of size 1 also as `y`
//   mode[0] ...            the frozen sign (+1 / -1) of zero crossing i (see below)
//   constants and definitions by name; pi
//
// Zero crossings: "zero_crossings": ["qd[0]", ...] declares g_i; the engine locates their
// sign changes as state events, and mode[i] holds the sign g_i had when the block last
// updated its modes (+1 at the start when g_i = 0). Writing `mode[0]` where the maths say
// sign(qd[0]) keeps the right-hand side smooth between events, so the integrator never
// steps across the jump (no chattering step sizes); `sign(qd[0])` itself is evaluated as
// is at every call.
//
// Direct feedthrough is what the expressions read: an output reads input q directly when
// its expressions (or the definitions they use) name an element of q.
#pragma once

#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <vector>

#include "framework/core/block.hpp"
#include "blocks/equations/expression_system.hpp"

namespace blocksim {

class EquationBlock : public Block {
 public:
  struct Settings {
    nlohmann::json inputs, states, constants, definitions, outputs, derivatives, zero_crossings, jacobian;
  };
  // `with_states`: an `ode` block (states and derivatives read, default outputs = states).
  EquationBlock(const Settings& s, bool with_states);

  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;

  // With a "jacobian" parameter: its expressions, compiled like the others.
  bool has_jacobian() const override { return has_jac_; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;

  const expr::ExpressionSystem& system() const { return sys_; }

 private:
  struct Vars {  // a vector the engine gives, copied into slots (and its scalar alias)
    int port = -1;
    int slot = 0, size = 0, alias = -1;
  };
  struct Output {
    int group = -1;           // expressions, or
    int state = 0, size = 0;  // a state vector as is
  };
  struct JacPart {  // one part of the partial derivatives: a group of expressions, or ones
    JacobianPart part;
    int group = -1;  // -1: the identity of a state output
  };
  // The constructor's phases, in the order the names must exist: inputs, states (their
  // initial values and names), modes, constants and definitions, outputs, derivatives.
  void read_inputs(const Settings& s);
  Eigen::VectorXd read_states(const Settings& s, std::vector<std::string>& state_names);
  std::vector<std::string> read_zero_crossing_names(const Settings& s, std::vector<expr::Origin>& where);
  void read_constants_and_definitions(const Settings& s);
  void read_outputs(const Settings& s, bool with_states, const std::vector<std::string>& state_names);
  void read_derivatives(const Settings& s, const std::vector<std::string>& state_names);
  // "jacobian": each key's matrix read into the entries of its part, every pair the
  // expressions read checked to be there, the parts declared.
  struct JacEntry {
    int r, c;
    std::string e;
    expr::Origin at;
  };
  using JacEntries = std::vector<std::pair<JacobianPart, std::vector<JacEntry>>>;
  void read_jacobian(const Settings& s, const std::vector<std::string>& state_names,
                     const std::vector<std::string>& output_names);
  // One key "row/column" and its matrix; returns the (row group, column variable) it gives.
  std::pair<std::string, std::string> read_jacobian_key(const std::string& key, const nlohmann::json& matrix,
                                                        const void* member, const std::vector<std::string>& state_names,
                                                        const std::vector<std::string>& output_names,
                                                        JacEntries& parts);
  void require_jacobian_pairs(const void* member, const std::vector<std::string>& state_names,
                              const std::vector<std::string>& output_names,
                              const std::vector<std::pair<std::string, std::string>>& given) const;
  void declare_jacobian_parts(JacEntries& parts);
  using Workspace = std::unique_ptr<expr::ExpressionWorkspace>;
  expr::ExpressionWorkspace& load(const Context& ctx, const int* modes) const;

  expr::ExpressionSystem sys_;
  int t_slot_ = 0;
  std::vector<Vars> inputs_;
  std::vector<Vars> states_;  // port = offset in the state vector
  int mode_slot_ = 0, num_zc_ = 0;
  std::vector<Output> outputs_;
  int derivatives_ = -1, zero_crossings_ = -1;
  bool has_jac_ = false;
  std::vector<JacPart> jac_parts_;
  ScratchIndex<Workspace> ws_;
};

}  // namespace blocksim
