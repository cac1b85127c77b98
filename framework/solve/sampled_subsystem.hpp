// SampledSubsystem: a part of a diagram run as a digital controller runs on a robot.
//
// A subsystem written with "sample_time": Ts (and "method", "substeps") becomes one
// discrete block at load time (loader/sampled_groups.hpp). Its inner blocks (continuous
// ones: observer, control law, estimator ...) form a diagram of their own; at each hit t_k
// the block
//   1. samples its inputs u_k (the signals the subsystem's exposed inputs read),
//   2. lets the inner blocks choose their modes at (t_k, x_k, u_k) (a saturation's side),
//   3. computes the inner outputs y_k = h(t_k, x_k, u_k), held until t_{k+1},
//   4. advances the inner state over one period with the inputs held,
//        x_{k+1} = Phi(x_k, u_k)   (forward Euler or classic RK4, `substeps` steps of Ts/m;
//                                   or "exact": x_{k+1} = e^(M Ts) [x_k; u_k] for linear
//                                   time-invariant inner blocks, M their Jacobian),
// which is DiscreteBlock's y_k = g(xd_k, u_k), xd_{k+1} = f(xd_k, u_k) with the inner
// diagram as g and f. The inner modes are frozen over a period and chosen again at the next
// hit; inner zero crossings are not located (a digital controller does not see them).
//
// The held inputs are inner states of their own ("inports": zero derivatives, output =
// state), so xd = [inner states, u] and x_{k+1} still holds u_k: the inner signals between
// hits (for logging) are evaluated from [x_k, u_k] when read.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "framework/solve/compiled_diagram.hpp"
#include "framework/solve/discrete_block.hpp"

namespace blocksim {

class RunContext;

class SampledSubsystem final : public DiscreteBlock {
 public:
  enum class Method { euler, rk4, exact };
  // "euler", "rk4", "exact"; false for anything else.
  static bool parse_method(const std::string& name, Method& m);
  static const char* method_name(Method m);

  struct Input {
    std::string name;  // the exposed input ("y")
    int size = 0;
    int state_offset = 0;  // of its inport's state in the inner state vector
  };
  struct Output {
    std::string name;  // the exposed output ("u"), or for a derived output "law.u"
    PortId inner;      // the inner output port it is
  };
  // `derived`: inner outputs read between hits (logged signals), as outputs of their own
  // named "block.port" (the diagram logs them as "<this block>/block.port").
  SampledSubsystem(SampleTime st, Method method, int substeps, std::unique_ptr<CompiledDiagram> inner,
                   std::vector<Input> inputs, std::vector<Output> outputs, std::vector<Output> derived);
  ~SampledSubsystem() override;

  // It samples its inputs at its own hits, whatever drives them (as a hold does).
  bool is_rate_transition() const override { return true; }
  const CompiledDiagram& inner() const { return *inner_; }
  Method method() const { return method_; }
  int substeps() const { return substeps_; }

  // Makes an inport: the inner block standing for a sampled input of `size` elements.
  static BlockPtr make_inport(int size);

 private:
  struct Work;
  static std::vector<Port> input_ports(const std::vector<Input>& in);
  static std::vector<Port> output_ports(const CompiledDiagram& inner, const std::vector<Output>& out);
  static int held_size(const CompiledDiagram& inner, const std::vector<Output>& out);
  void step(const Context& ctx, const Eigen::Ref<const Eigen::VectorXd>& xd, const Eigen::Ref<const Eigen::VectorXd>& u,
            Eigen::Ref<Eigen::VectorXd> xd_next, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_derived_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  // Inner modes chosen and outputs evaluated at (t, x): throws SimulationError on a fault.
  void evaluate(RunContext& c, double t, Eigen::VectorXd& x) const;
  void advance_fixed_step(Work& w, double t, Eigen::VectorXd& x) const;
  void advance_exactly(Work& w, double t, Eigen::VectorXd& x) const;

  std::unique_ptr<CompiledDiagram> inner_;
  Method method_;
  int substeps_;
  std::vector<Input> inputs_;
  std::vector<Output> outputs_, derived_;
  int first_derived_ = 0;  // port index of derived_[0]
  ScratchIndex<std::unique_ptr<Work>> work_;
};

}  // namespace blocksim
