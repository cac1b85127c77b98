// ExpressionSystem: the equations of an `expression` or `ode` block, parsed once at load,
// evaluated without allocating.
//
// A system has *variables* (t, the elements of the block's inputs, states and modes: slots
// of one array the block fills before it evaluates), *constants* (named numbers, folded
// into the bytecode), *definitions* (intermediate results, "name = expression", in order,
// each readable by the ones after it) and *groups*: the lists of expressions one
// evaluation computes (one output port, the derivatives, the zero crossings).
//
// The maths are muParser's (Debian's libmuparser-dev): each group is compiled to bytecode
// as one multi-expression "d1 = ..., d2 = ..., e1, e2" holding only the definitions it
// reads, so an evaluation is one bytecode run into a fixed stack. Names may carry an index,
// `q[0]`: brackets are name characters here, so an element is one variable, not an
// indexing operation.
//
// A system is immutable once built and shared by every run; each run evaluates it in its
// own ExpressionWorkspace (the variable array and the compiled parsers, which point into
// it), made once per run context.
#pragma once

#include <deque>
#include <memory>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace mu {
class Parser;
}

namespace blocksim::expr {

// Where a piece of text came from, for errors: the settings member (see reject_at) and the
// JSON pointer below it, "/tau/1".
struct Origin {
  const void* member = nullptr;
  std::string subpath;
};

class ExpressionWorkspace;

class ExpressionSystem {
 public:
  ExpressionSystem();
  ~ExpressionSystem();
  ExpressionSystem(ExpressionSystem&&) noexcept;
  ExpressionSystem& operator=(ExpressionSystem&&) noexcept;

  // A variable the block writes before evaluating; returns its slot. Names are checked
  // (letters, digits, '_', an optional [index]; not taken).
  int add_variable(const std::string& name, const Origin& where);
  void add_constant(const std::string& name, double value, const Origin& where);
  // "name = expression"; returns the definition's slot.
  int add_definition(const std::string& text, const Origin& where);
  // A list of expressions evaluated together; returns the group's id.
  int add_group(const std::vector<std::string>& expressions, const std::vector<Origin>& where);

  int num_slots() const { return static_cast<int>(slots_.size()); }
  int group_size(int group) const;
  // The variable slots a group reads, through its definitions too (sorted).
  const std::vector<int>& slots_read(int group) const;
  // Every name an expression may use here, for error messages and `blocksim blocks`.
  std::string known_names() const;

  // A fresh workspace (parsers compiled for this system); every run context makes one.
  std::unique_ptr<ExpressionWorkspace> make_workspace() const;

 private:
  friend class ExpressionWorkspace;
  struct Slot {
    std::string name;
    bool definition = false;
  };
  struct Definition {
    int slot;
    std::string name, text;
    std::vector<int> reads;  // slots read directly
  };
  // muParser compiles at most 20000 characters at once: a group's expressions are split
  // into chunks, each a multi-expression with the definitions its expressions read.
  struct Chunk {
    std::string compiled;
    int first = 0, count = 0;  // the group's expressions it computes
    int skip = 0;              // definitions in front of them
    std::vector<int> slots;    // the variables and definitions it names (all it defines)
  };
  struct Group {
    std::vector<std::string> text;
    std::vector<int> reads;  // variable slots, through definitions
    std::vector<Chunk> chunks;
  };
  void check_name(const std::string& name, const Origin& where) const;
  // Parses `text` alone; the slots it reads. Errors name the column (offset by `column0`).
  std::vector<int> parse(const std::string& text, const Origin& where, int column0);
  // Binds the variables `slots` (every one when empty) and every constant.
  void define(mu::Parser& p, double* storage, const std::vector<int>* slots) const;
  void probe_variable(const std::string& name, int slot);
  // The definitions (indices into defs_) the expressions reading `slots` need, in order.
  std::vector<int> definitions_for(const std::vector<int>& slots) const;

  std::vector<Slot> slots_;
  std::unordered_set<std::string> names_;
  std::vector<std::pair<std::string, double>> constants_;
  std::vector<Definition> defs_;
  std::unordered_map<int, int> def_of_slot_;
  std::vector<Group> groups_;
  // The parser every expression is checked with at load (variables bound to probe_store_).
  std::unique_ptr<mu::Parser> probe_;
  std::deque<double> probe_store_;
  std::unordered_map<const double*, int> probe_slot_;
};

// One run's evaluation memory for one system.
class ExpressionWorkspace {
 public:
  explicit ExpressionWorkspace(const ExpressionSystem& system);
  ~ExpressionWorkspace();
  ExpressionWorkspace(const ExpressionWorkspace&) = delete;
  ExpressionWorkspace& operator=(const ExpressionWorkspace&) = delete;

  double* slots() { return values_.data(); }
  // Evaluates a group with the variables as they are; returns its values (group_size of
  // them), valid until the next evaluation of this group.
  const double* eval(int group);

 private:
  std::vector<double> values_;
  struct Compiled {
    std::unique_ptr<mu::Parser> parser;
    int first = 0, count = 0, skip = 0;
  };
  std::vector<std::vector<Compiled>> groups_;  // per group, per chunk
  std::vector<std::vector<double>> results_;   // per group of several chunks
};

}  // namespace blocksim::expr
