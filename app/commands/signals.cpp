// `blocksim signals`: every signal a diagram can log, with its size and whether it is logged.
#include <CLI/CLI.hpp>

#include <iomanip>
#include <set>

#include "app/commands.hpp"
#include "app/commands/command.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/core/registry.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/compiled_diagram.hpp"
#include "framework/solve/run_context.hpp"

namespace blocksim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

class SignalsCommand final : public Command {
 public:
  CLI::App* add_to(CLI::App& app) override {
    CLI::App* sub =
        app.add_subcommand("signals", "list every signal a diagram can log (block.port, size, logged or not)");
    sub->add_option("diagram", file_, "diagram JSON file")->required();
    sub->add_flag("--json", json_, "as JSON");
    return sub;
  }

  int execute(CommandContext& ctx) override {
    const BlockRegistry& registry = ctx.registry;
    LoadOptions& load_options = ctx.load;
    std::ostream& out = ctx.out;
    LoadedDiagram d = load_diagram(file_, registry, load_options);
    const CompiledDiagram& cd = *d.diagram;
    std::set<std::string> logged;
    for (const auto& c : cd.logged_columns()) logged.insert(c.substr(0, c.rfind('[')));
    json list = json::array();
    std::size_t width = 6;
    for (int b = 0; b < cd.num_blocks(); ++b)
      for (int i = 0; i < cd.block(b).num_outputs(); ++i) {
        const auto& op = cd.block(b).output_port(i);
        const std::string name = cd.block_name(b) + "." + op.name;
        width = std::max(width, name.size());
        list.push_back({{"signal", name},
                        {"size", op.size},
                        {"logged", logged.count(name) > 0},
                        {"block_type", cd.block_type(b)},
                        {"size_rule", op.doc}});
      }
    if (json_) {
      out << list.dump(2) << "\n";
      return kExitOk;
    }
    out << d.spec.name << ": " << list.size() << " signals, " << logged.size() << " logged (" << cd.logged_width()
        << " columns); log a signal with \"log\" in the diagram or --log SIGNAL\n";
    out << std::left << std::setw(static_cast<int>(width) + 2) << "signal" << std::setw(6) << "size" << std::setw(8)
        << "logged"
        << "block type\n";
    for (const auto& e : list)
      out << std::left << std::setw(static_cast<int>(width) + 2) << e["signal"].get<std::string>() << std::setw(6)
          << e["size"].get<int>() << std::setw(8) << (e["logged"].get<bool>() ? "yes" : "no")
          << e["block_type"].get<std::string>() << "\n";
    return kExitOk;
  }

 private:
  std::string file_;
  bool json_ = false;
};

}  // namespace

std::unique_ptr<Command> make_signals_command() { return std::make_unique<SignalsCommand>(); }

}  // namespace blocksim
