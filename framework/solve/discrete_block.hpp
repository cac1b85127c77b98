// DiscreteBlock: the base of blocks updated at sample hits and held in between (zero-order
// hold), Simulink's discrete semantics on top of the engine's time events and modes.
//
// A block with sample time [Ts, offset] has hits at t_k = offset + k Ts. At a hit it reads
// its input u_k and computes, from its discrete state xd_k, the output y_k (held until the
// next hit) and the next state xd_{k+1}:
//
//     y_k = g(xd_k, u_k),   xd_{k+1} = f(xd_k, u_k)        (step())
//
// How it runs: the hits are time breakpoints, so the integrator stops exactly at each one;
// there the engine calls update_modes() on every block with modes, re-evaluating the
// signals after each change and repeating until nothing changes. The block keeps
// [y, xd_{k+1}, xd_k] in the engine's state vector (constant between hits: zero
// derivatives) and the index k of the hit it last took in a mode. The first call at hit k
// commits xd_k; every call recomputes y_k and xd_{k+1} from xd_k and the input as it is
// now. So a discrete block reading another one's output at the same hit sees this hit's
// value, whatever the order the blocks are called in (as in Simulink), and a call at a
// state event between hits changes nothing. Outputs depend on the state only (no
// feedthrough): between hits they are constants of the continuous integration.
#pragma once

#include <Eigen/Core>

#include <climits>
#include <string>
#include <vector>

#include "framework/core/block.hpp"
#include "framework/solve/output_grid.hpp"
#include "framework/core/param_list.hpp"

namespace blocksim {

// A periodic sample time: hits at offset + k period, 0 <= offset < period.
struct SampleTime {
  double period = 0.0;
  double offset = 0.0;
  // The index k of the hit at t, or LONG_MIN when t is no hit (a few ulps of slack).
  long hit_index(double t) const;
  // "[Ts, offset]" as `blocksim check` prints it.
  std::string describe() const;
};

// Reads a "sample_time" parameter (the settings member holding it): Ts or [Ts, offset];
// rejects Ts <= 0 and offsets outside [0, Ts) at that parameter.
SampleTime sample_time_of(const Eigen::VectorXd& member);

// The signal size of a block with an `initial` value and a `size` parameter (the members
// holding them): the length of a vector initial value, else `size`; rejects a size that
// disagrees with the vector. Returns the initial value broadcast to that size.
Eigen::VectorXd sized_initial(const Eigen::VectorXd& initial, const Given<int>& size);
// The parameters discrete blocks share: "sample_time" (Ts or [Ts, offset], required) and
// "size" (of a signal whose `initial` value is a number).
ParamSpec sample_time_param();
ParamSpec signal_size_param();

class DiscreteBlock : public Block {
 public:
  // --- Block ---
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const final;
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const final;
  bool derivatives_read_inputs() const final { return false; }
  bool derivatives_are_zero() const final { return true; }
  void sample_hits(double t0, double t1, std::vector<double>& out) const final;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const final;
  bool has_jacobian() const final { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const final;

  const SampleTime& sample_time() const { return st_; }
  // A block that may read a discrete signal of another rate (a hold: it samples whatever
  // it is given); the loader refuses other discrete blocks wired across rates.
  virtual bool is_rate_transition() const { return false; }
  int discrete_size() const { return nd_; }

  // Hits in one run at most (each is an integrator restart): a sample time far below the
  // run's length is refused with the count rather than run for hours.
  static constexpr long kMaxHits = 10'000'000;

 protected:
  struct Port {
    std::string name;
    int size = 0;
    std::string doc;
  };
  // One input u (size nu) and one output y (size ny); y before the first hit is y0, the
  // discrete state starts at xd0.
  DiscreteBlock(SampleTime st, int nu, int ny, const Eigen::VectorXd& y0, const Eigen::VectorXd& xd0,
                std::string u_doc = {}, std::string y_doc = {});
  // Several inputs and held outputs: step() sees the inputs one after the other in u and
  // writes the outputs one after the other in y (y0 likewise).
  DiscreteBlock(SampleTime st, const std::vector<Port>& inputs, const std::vector<Port>& outputs,
                const Eigen::VectorXd& y0, const Eigen::VectorXd& xd0);
  // y_k and xd_{k+1} from xd_k and u_k (xd_next and xd never alias); ctx is the block's
  // context at the hit (its time is t_k, its scratch the run's).
  virtual void step(const Context& ctx, const Eigen::Ref<const Eigen::VectorXd>& xd,
                    const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> xd_next,
                    Eigen::Ref<Eigen::VectorXd> y) const = 0;
  // An output that is not held but computed from the state when read (a sampled
  // subsystem's inner signals, for logging); its calc_derived_output says how. Such outputs
  // feed nothing in the diagram (their partial derivatives are declared zero).
  int declare_derived_output(std::string name, int size, std::string doc = {});
  virtual void calc_derived_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  // Between hits k and k+1: xd_k and xd_{k+1} as the state holds them.
  Eigen::Map<const Eigen::VectorXd> committed_state(const Context& ctx) const {
    return {ctx.state().data() + ny_ + nd_, nd_};
  }
  Eigen::Map<const Eigen::VectorXd> next_state(const Context& ctx) const { return {ctx.state().data() + ny_, nd_}; }
  double period() const { return st_.period; }
  // The hit time t_k of index k, as the decimal values written.
  double hit_time(long k) const { return hits_.at(k); }

 private:
  static constexpr int kNoHit = INT_MIN;
  SampleTime st_;
  OutputGrid hits_;  // t_k as the decimal values written (3 * 0.1 is 0.3, not 0.30000000000000004)
  int ny_, nd_, nu_;
  std::vector<int> y_offset_;             // per held output, in y
  int held_ = 0;                          // outputs 0 .. held_-1 are held
  ScratchIndex<Eigen::VectorXd> before_;  // [y, xd_next] before a call: did it change them?
  ScratchIndex<Eigen::VectorXd> u_all_;   // the inputs one after the other (several inputs)
};

}  // namespace blocksim
