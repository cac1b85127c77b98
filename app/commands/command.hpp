// One object per subcommand of `blocksim`: it declares its options on the parser and runs
// when it is the one chosen. app/commands.cpp builds the parser from the list
// all_commands() gives and dispatches to the chosen one.
#pragma once

#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace blocksim {

class BlockRegistry;
class StopToken;
struct LoadOptions;

// What a command runs with: the registry (built-in types and those of --plugin), the load
// options (--set, --include-path), the --plugin files as given, the stop request (SIGINT,
// SIGTERM) and the streams.
struct CommandContext {
  const BlockRegistry& registry;
  LoadOptions& load;
  const std::vector<std::string>& plugins;
  const StopToken& stop;
  std::ostream& out;
  std::ostream& err;
};

class Command {
 public:
  virtual ~Command() = default;
  // Adds the subcommand with its options to `app` and returns it.
  virtual CLI::App* add_to(CLI::App& app) = 0;
  // Whether the subcommand takes --plugin and --include-path (it loads diagrams or types).
  virtual bool takes_plugins() const { return true; }
  // Whether it takes --set NAME=VALUE (it loads a diagram whose values can be replaced).
  virtual bool takes_set() const { return true; }
  // Runs the command once the command line is parsed; returns the exit code. An InputError
  // it throws is bad input (exit 2); another exception is a failure (exit 1).
  virtual int execute(CommandContext& ctx) = 0;
};

// The subcommands, in the order `blocksim --help` lists them.
std::unique_ptr<Command> make_run_command();
std::unique_ptr<Command> make_check_command();
std::unique_ptr<Command> make_signals_command();
std::unique_ptr<Command> make_draw_command();
std::unique_ptr<Command> make_plot_command();
std::unique_ptr<Command> make_compare_command();
std::unique_ptr<Command> make_stiffness_command();
std::unique_ptr<Command> make_check_jacobian_command();
std::unique_ptr<Command> make_stability_command();
std::unique_ptr<Command> make_linearize_command();
std::unique_ptr<Command> make_sweep_command();
std::unique_ptr<Command> make_sweep_merge_command();
std::unique_ptr<Command> make_blocks_command();
std::unique_ptr<Command> make_schema_command();

std::vector<std::unique_ptr<Command>> all_commands();

}  // namespace blocksim
