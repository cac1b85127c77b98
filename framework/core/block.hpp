// Block: the unit a diagram is made of.
//
// A block type derives from Block and declares everything in its constructor: input and
// output ports with their sizes, which inputs each output reads directly (direct
// feedthrough), and its continuous states with their initial values. Its maths are const:
//
//   y_port = h_port(t, x, u)     one calc function per output port, declared with the port
//                                 (derive from LeafBlock<MyBlock>):
//                                 declare_output("y", n, &MyBlock::calc_y, Feedthrough::none())
//   calc_derivatives(ctx, xdot)   xdot   = f(t, x, u)
//
// (A block deriving from Block directly overrides calc_output(port, ctx, y) instead.)
//
// `ctx` gives the time, this block's own slice of the state vector and its inputs as
// Eigen maps. A block never sees the solver, other blocks or the global state: the engine
// hands it views of its own slices, and calls it at whatever trial points the solver needs,
// so a block keeps no simulation state in its members. A block is immutable once built and
// may be evaluated from several runs (threads) at once: the memory it computes in is
// *scratch*, declared in the constructor with declare_scratch(prototype) and reached at
// evaluation time through the Context (ctx.scratch(index)); every run context holds its
// own, made when the run context is made, so no evaluation allocates.
//
// Discontinuities, the way mature simulators handle them:
// * Time events: a block lists the instants where its outputs jump in time_breakpoints();
//   the engine stops the integrator exactly there and restarts it. Within one integration
//   segment the engine never shows a block a time at or past the segment's end, so a block
//   written as "t < t_switch ? a : b" is smooth over every segment.
// * State events: a block declares zero-crossing functions g(t, x, u) and integer modes.
//   Between events the modes are frozen, so outputs and derivatives are smooth; the
//   integrator locates sign changes of g (CVODE's rootfinding, bisection for fixed-step
//   methods); at each one the engine calls update_modes(), where the block picks its new
//   modes and may reset its own states, then restarts the integrator.
#pragma once

#include <Eigen/Core>

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <typeinfo>
#include <utility>
#include <vector>

namespace blocksim {

// Scratch memory of one block in one run context (see declare_scratch).
class ScratchBase {
 public:
  virtual ~ScratchBase() = default;
};
template <class T>
class Scratch final : public ScratchBase {
 public:
  template <class Make>
  explicit Scratch(const Make& make) : value(make()) {}  // made in place, never copied
  T value;
};
// What declare_scratch returns: the handle a block keeps to find its scratch in a Context.
template <class T>
struct ScratchIndex {
  int index = -1;
};

struct InputPortDecl {
  std::string name;
  int size = 0;
  bool optional = false;  // an unconnected optional input reads zeros
  std::string doc;
};

struct OutputPortDecl {
  std::string name;
  int size = 0;
  std::vector<int> feedthrough;  // input ports this output reads directly
  std::string doc;
};

// Which inputs an output reads directly (at the same instant). The default is every input:
// the safe choice, as a forgotten declaration can only make the engine see an algebraic
// loop that is not there, never hide one that is. Say none() for outputs that depend on
// the state and time only (integrators, plants, observers), of({...}) to list inputs.
class Feedthrough {
 public:
  static Feedthrough all() { return Feedthrough(true, {}); }
  static Feedthrough none() { return Feedthrough(false, {}); }
  static Feedthrough of(std::vector<int> inputs) { return Feedthrough(false, std::move(inputs)); }
  bool is_all() const { return all_; }
  const std::vector<int>& inputs() const { return inputs_; }

 private:
  Feedthrough(bool all, std::vector<int> inputs) : all_(all), inputs_(std::move(inputs)) {}
  bool all_;
  std::vector<int> inputs_;
};

// A view of one input: where the engine keeps the driving signal.
struct InputSlot {
  const double* data = nullptr;
  int size = 0;
};

// What a block sees during one evaluation. Built by the engine; cheap to copy.
class Context {
 public:
  double time() const { return t_; }
  int num_states() const { return nx_; }
  Eigen::Map<const Eigen::VectorXd> state() const { return {x_, nx_}; }
  Eigen::Map<const Eigen::VectorXd> input(int port) const { return {inputs_[port].data, inputs_[port].size}; }
  // The block's discrete modes (frozen between events).
  int mode(int i) const { return modes_[i]; }
  int num_modes() const { return nm_; }
  // This run's copy of the scratch the block declared (declare_scratch). The Context is
  // const, the scratch it points at is this run's own, writable memory.
  template <class T>
  T& scratch(ScratchIndex<T> i) const {
    return static_cast<Scratch<T>*>(scratch_[i.index])->value;
  }

  // For the engine, and for tests and tools that evaluate a block on its own.
  Context(double t, const double* x, int nx, const InputSlot* inputs, const int* modes = nullptr, int nm = 0,
          ScratchBase* const* scratch = nullptr)
      : t_(t), x_(x), nx_(nx), inputs_(inputs), modes_(modes), nm_(nm), scratch_(scratch) {}
  Context() = default;
  void set_time(double t) { t_ = t; }
  void set_state(const double* x) { x_ = x; }
  void set_inputs(const InputSlot* inputs) { inputs_ = inputs; }

 private:
  double t_ = 0.0;
  const double* x_ = nullptr;
  int nx_ = 0;
  const InputSlot* inputs_ = nullptr;
  const int* modes_ = nullptr;
  int nm_ = 0;
  ScratchBase* const* scratch_ = nullptr;
};

// One matrix of a block's partial derivatives: d xdot/d x, d xdot/d u_i, d y_p/d x or
// d y_p/d u_i (u_i: input port i, y_p: output port p).
struct JacobianPart {
  enum Kind { kXX, kXU, kYX, kYU };
  Kind kind = kXX;
  int output = -1, input = -1;
  static JacobianPart dxdot_dx() { return {kXX, -1, -1}; }
  static JacobianPart dxdot_du(int input) { return {kXU, -1, input}; }
  static JacobianPart dy_dx(int output) { return {kYX, output, -1}; }
  static JacobianPart dy_du(int output, int input) { return {kYU, output, input}; }
  bool operator==(const JacobianPart&) const = default;
};

// The entries of a sparse part, (row, column) pairs; its values are stored in this order.
using SparsityPattern = std::vector<std::pair<int, int>>;
SparsityPattern diagonal_pattern(int n);

class Block;

// Where each partial-derivative matrix of one block lives in a buffer: dense parts
// column-major, sparse parts (declared by a block with declare_sparsity) as their values in
// the order of their pattern.
struct JacobianLayout {
  struct Part {
    int offset = -1;  // -1: no such matrix (an output that does not read that input)
    int rows = 0, cols = 0;
    const SparsityPattern* pattern = nullptr;  // null: dense
    int num_values() const { return pattern ? static_cast<int>(pattern->size()) : rows * cols; }
  };
  // `use_sparsity`: honour the block's declared patterns (false: every part dense, for
  // blocks differenced by the engine).
  JacobianLayout(const Block& b, bool use_sparsity);
  const Part& part(const JacobianPart& p) const;
  int nx = 0, ni = 0, no = 0;
  std::vector<Part> parts;  // [xx, xu_0..xu_ni-1, yx_0..yx_no-1, yu_(p*ni+i)...]
  long total = 0;           // doubles in all
};

// The partial derivatives of one block, as Eigen maps into the engine's memory (what
// Block::calc_jacobian fills). Cheap to copy.
class BlockJacobian {
 public:
  BlockJacobian(const JacobianLayout& l, double* data) : l_(&l), data_(data) {}
  // A dense part as a matrix; throws for a part declared sparse or absent.
  Eigen::Map<Eigen::MatrixXd> matrix(const JacobianPart& p) const {
    const auto& q = l_->part(p);
    if (q.offset < 0 || q.pattern) throw std::logic_error("BlockJacobian::matrix: that part is sparse or absent");
    return {data_ + q.offset, q.rows, q.cols};
  }
  Eigen::Map<Eigen::MatrixXd> dxdot_dx() const { return matrix(JacobianPart::dxdot_dx()); }
  Eigen::Map<Eigen::MatrixXd> dxdot_du(int input) const { return matrix(JacobianPart::dxdot_du(input)); }
  Eigen::Map<Eigen::MatrixXd> dy_dx(int output) const { return matrix(JacobianPart::dy_dx(output)); }
  // Only for an input the output reads directly (its feedthrough).
  Eigen::Map<Eigen::MatrixXd> dy_du(int output, int input) const { return matrix(JacobianPart::dy_du(output, input)); }
  // A sparse part's values, in the order of its declared pattern.
  Eigen::Map<Eigen::VectorXd> values(const JacobianPart& p) const {
    const auto& q = l_->part(p);
    if (q.offset < 0 || !q.pattern) throw std::logic_error("BlockJacobian::values: that part is dense or absent");
    return {data_ + q.offset, static_cast<Eigen::Index>(q.pattern->size())};
  }
  const JacobianLayout& layout() const { return *l_; }
  double* data() const { return data_; }

 private:
  const JacobianLayout* l_;
  double* data_;
};

class Block {
 public:
  virtual ~Block() = default;
  Block(const Block&) = delete;
  Block& operator=(const Block&) = delete;

  // --- structure, fixed after construction ---------------------------------
  int num_inputs() const { return static_cast<int>(inputs_.size()); }
  int num_outputs() const { return static_cast<int>(outputs_.size()); }
  const InputPortDecl& input_port(int i) const { return inputs_.at(static_cast<std::size_t>(i)); }
  const OutputPortDecl& output_port(int i) const { return outputs_.at(static_cast<std::size_t>(i)); }
  int find_input(const std::string& name) const;   // -1 when absent
  int find_output(const std::string& name) const;  // -1 when absent
  int num_states() const { return static_cast<int>(x0_.size()); }
  const Eigen::VectorXd& initial_state() const { return x0_; }

  // --- maths ---------------------------------------------------------------
  // y = h_port(t, x, u). LeafBlock implements it with the calc functions of the ports.
  virtual void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const = 0;
  virtual void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const;
  // How the block's outputs change in time, for sample times (framework/solve/sample_times.hpp):
  // a memoryless block that does not read the time (gain, sum, saturation ...) says
  // inherits: its outputs change only when its inputs do, so it takes their rate; a block
  // whose outputs never change says constant. Every other block is continuous (or
  // discrete: DiscreteBlock).
  enum class Timing { continuous, inherits, constant };
  virtual Timing timing() const { return Timing::continuous; }
  // False for a block whose derivatives never read its inputs (a discrete block: its
  // states change at hits only): the right-hand side then skips computing what feeds it.
  virtual bool derivatives_read_inputs() const { return true; }
  // True for a block whose derivatives are zero whatever its context (a discrete block's
  // held values, a sampled input): the right-hand side writes the zeros itself instead of
  // calling calc_derivatives. calc_derivatives must still write zeros.
  virtual bool derivatives_are_zero() const { return false; }

  // Instants in (t0, t1) where this block's outputs or derivatives jump in time.
  virtual void time_breakpoints(double t0, double t1, std::vector<double>& out) const;
  // The sample hits of a discrete block in (t0, t1) (framework/solve/discrete_block.hpp): time
  // breakpoints too, but recorded as the output grid says (no event rows) and counted as
  // sample hits.
  virtual void sample_hits(double t0, double t1, std::vector<double>& out) const;

  // --- state events --------------------------------------------------------
  int num_modes() const { return static_cast<int>(modes0_.size()); }
  const Eigen::VectorXi& initial_modes() const { return modes0_; }
  int num_zero_crossings() const { return static_cast<int>(zc_names_.size()); }
  const std::string& zero_crossing_name(int i) const { return zc_names_.at(static_cast<std::size_t>(i)); }
  // g(t, x, u) with the current (frozen) modes; an event is a sign change of an element.
  virtual void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const;
  // Called at the start, after every time breakpoint and at every state event. `crossed[i]`
  // is +1 / -1 when zero crossing i rose / fell through zero at this event, else 0. The
  // block writes its new modes into `modes` (it holds the current ones) and may reset its
  // own states in `x`. Returns true when it changed anything. The engine repeats the call
  // on every block until no block changes (modes can feed each other through signals).
  virtual bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                            Eigen::Ref<Eigen::VectorXd> x) const;

  // --- history (transport delays) -------------------------------------------
  // A block whose outputs read its inputs' past returns its delay (> 0) here. The engine
  // then keeps every integration step at most that long (so t - delay is always in the
  // past), calls reset_history() when a run starts and record_history() with its inputs
  // evaluated at the end of every accepted step and on both sides of every event and time
  // breakpoint (the same t twice), and makes t + delay a time breakpoint where
  // record_history() says the input jumped at t (it reappears as a time event of the
  // output), and at t0 + k delay, k = 1, 2, 3 (where the output leaves its initial value
  // and the kinks that follow: the method of steps' first pieces).
  // The history lives in the block's scratch. Rows are then evaluated on the solver's
  // thread (a writer thread's context has no history).
  virtual double history_delay() const { return 0.0; }
  // Whether the engine records the block's inputs (a delay with history_delay() > 0 does;
  // a variable delay, whose delay is an input, returns true with history_delay() 0: its
  // input's jumps are not made breakpoints, it finds them with zero crossings of its own).
  virtual bool records_history() const { return history_delay() > 0; }
  // The longest step the engine may take so that every past time the block reads is
  // recorded: history_delay() by default; a variable delay's lower bound on its delay.
  virtual double history_step_limit() const { return history_delay(); }
  virtual void reset_history(const Context& ctx) const;
  // Returns true when the input jumped at t (a second point at t, with other values).
  virtual bool record_history(const Context& ctx, double t) const;

  // --- partial derivatives (optional) ---------------------------------------
  // A block that knows its partial derivatives says so and fills them in calc_jacobian:
  // d xdot/d x, d xdot/d u_i, d y_p/d x and d y_p/d u_i (only for the inputs output p reads
  // directly), at (t, x, u) with the modes frozen. The matrices are zero on entry; write
  // the nonzero entries. The engine assembles the closed loop's Jacobian from them by the
  // chain rule through the schedule; a block without them is differenced on its own
  // states and inputs only (see framework/solve/jacobian.hpp).
  virtual bool has_jacobian() const { return false; }
  virtual void calc_jacobian(const Context& ctx, const BlockJacobian& J) const;

  // The pattern declared for a part, or null (dense).
  const SparsityPattern* sparsity(const JacobianPart& p) const;

  // --- scratch -------------------------------------------------------------
  int num_scratch() const { return static_cast<int>(scratch_makers_.size()); }
  // A fresh scratch `i` (run contexts call this once each).
  std::unique_ptr<ScratchBase> make_scratch(int i) const { return scratch_makers_.at(static_cast<std::size_t>(i))(); }
  // Empty for a block's own scratch; for a shared one (declare_shared_scratch) the key
  // that the blocks sharing it have in common.
  const std::string& scratch_key(int i) const { return scratch_keys_.at(static_cast<std::size_t>(i)); }

 protected:
  Block() = default;
  // Returns the port index; keep it, never look a port up by name in the maths.
  int declare_input(std::string name, int size, std::string doc = {}, bool optional = false);
  // An output that reads every input directly (also inputs declared after it).
  int declare_output(std::string name, int size, std::string doc = {});
  int declare_output(std::string name, int size, Feedthrough feedthrough, std::string doc = {});

  void declare_state(Eigen::VectorXd x0) { x0_ = std::move(x0); }
  void declare_modes(Eigen::VectorXi initial) { modes0_ = std::move(initial); }
  // One name per zero-crossing function ("qd[0]", "lower[1]"), used in event statistics.
  void declare_zero_crossings(std::vector<std::string> names) { zc_names_ = std::move(names); }
  // The structure of one part of the partial derivatives (for blocks with has_jacobian()):
  // the (row, column) entries that can be nonzero, e.g. diagonal_pattern(n) for an
  // elementwise block; an empty pattern for a part that is always zero. Undeclared parts
  // are dense. Large blocks need this: a 10^5-element integrator's d y/d x is diagonal.
  void declare_sparsity(const JacobianPart& part, SparsityPattern entries);
  // All inputs declared so far: for outputs that read every input.
  std::vector<int> all_inputs() const;
  // Memory the block computes in: `make()` returns it, sized (so evaluations never
  // allocate), and every run context gets its own, made by calling `make` once; reach it
  // with ctx.scratch(index). E.g.  ws_ = declare_scratch([n] { return ArmWorkspace(n); });
  template <class Make>
  auto declare_scratch(Make make) {
    return declare_scratch_keyed(std::string(), std::move(make));
  }
  // Scratch that every block of a diagram declaring the same `key` (and type) shares in a
  // run context: one is made, by the first such block's `make`. For memory that holds a
  // pure function's last result, e.g. an arm model's D(q) and h(q, qd), which an observer
  // and a control law evaluate at the same estimate (see model::ArmEvalMemo).
  template <class Make>
  auto declare_shared_scratch(const std::string& key, Make make) {
    using T = decltype(make());
    return declare_scratch_keyed(key + "\n" + typeid(T).name(), std::move(make));
  }

 private:
  template <class Make>
  auto declare_scratch_keyed(std::string key, Make make) {
    using T = decltype(make());
    scratch_makers_.push_back([make] { return std::make_unique<Scratch<T>>(make); });
    scratch_keys_.push_back(std::move(key));
    return ScratchIndex<T>{static_cast<int>(scratch_makers_.size()) - 1};
  }

  std::vector<InputPortDecl> inputs_;
  std::vector<OutputPortDecl> outputs_;
  std::vector<bool> feeds_all_;  // per output: declared with Feedthrough::all()
  Eigen::VectorXd x0_;
  Eigen::VectorXi modes0_;
  std::vector<std::string> zc_names_;
  std::vector<std::function<std::unique_ptr<ScratchBase>()>> scratch_makers_;
  std::vector<std::string> scratch_keys_;
  std::vector<std::pair<JacobianPart, std::unique_ptr<SparsityPattern>>> sparsity_;
};

// The base of every block whose output ports are computed by functions of their own (as
// Drake's LeafSystem): each output port is declared with its calc function, a const member
// function of the block, so no code branches on port numbers. A block with one output, or
// with outputs made alike from data (demux's slices, an expression block's outputs),
// derives from Block and overrides calc_output(port, ...) instead.
//
//   class Arm final : public LeafBlock<Arm> {
//     explicit Arm(const Params& p) {
//       declare_output("q", n, &Arm::calc_q, Feedthrough::none(), "n");
//       declare_output("qd", n, &Arm::calc_qd, Feedthrough::none(), "n");
//     }
//     void calc_q(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
//     ...
//
// One virtual call and one member-function call per output: as cheap as a hand-written
// switch.
template <class Derived>
class LeafBlock : public Block {
 public:
  using Calc = void (Derived::*)(const Context&, Eigen::Ref<Eigen::VectorXd>) const;
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const final {
    (static_cast<const Derived*>(this)->*calc_[static_cast<std::size_t>(port)])(ctx, y);
  }

 protected:
  LeafBlock() = default;
  // Every output of a LeafBlock has a calc function (Block's other overloads are hidden).
  int declare_output(std::string name, int size, Calc calc, Feedthrough feedthrough = Feedthrough::all(),
                     std::string doc = {}) {
    if (!calc) throw std::logic_error("output port " + name + " declared without a calc function");
    const int port = Block::declare_output(std::move(name), size, std::move(feedthrough), std::move(doc));
    calc_.push_back(calc);
    return port;
  }

 private:
  std::vector<Calc> calc_;  // per output port
};

// Owner of a block made by a BlockRegistry: holds the plugin library whose code the block
// runs (empty for built-in blocks) and lets it go only after the block is deleted.
struct BlockDeleter {
  std::shared_ptr<void> library;
  void operator()(Block* b) {
    delete b;
    library.reset();  // after the block's code has run for the last time
  }
};
using BlockPtr = std::unique_ptr<Block, BlockDeleter>;

}  // namespace blocksim
