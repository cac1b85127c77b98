// `blocksim draw`: the diagram as a Graphviz drawing.
#include <CLI/CLI.hpp>

#include <filesystem>

#include "app/commands.hpp"
#include "app/commands/command.hpp"
#include "app/draw.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/core/registry.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/run_context.hpp"

namespace blocksim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

class DrawCommand final : public Command {
 public:
  CLI::App* add_to(CLI::App& app) override {
    CLI::App* sub = app.add_subcommand("draw", "draw a diagram (Graphviz): blocks, ports, wires, subsystems, loops");
    sub->add_option("diagram", file_, "diagram JSON file")->required();
    sub->add_option("--out,-o", out_,
                    "FILE.svg, .png, .pdf (through Graphviz's dot) or .dot (default: <diagram>.svg here)");
    sub->add_flag("--flat", flat_, "the flattened diagram: no subsystem boxes, hierarchical names");
    sub->add_option("--depth", depth_, "draw subsystems nested N levels deep or more as single blocks (0: every one)")
        ->check(CLI::Range(0, 64));
    return sub;
  }

  int execute(CommandContext& ctx) override {
    const BlockRegistry& registry = ctx.registry;
    LoadOptions& load_options = ctx.load;
    std::ostream& out = ctx.out;
    std::ostream& err = ctx.err;
    DiagramForDrawing d = load_for_drawing(file_, registry, load_options);
    const std::string dest = out_.empty() ? fs::path(file_).stem().string() + ".svg" : out_;
    try {
      write_drawing(diagram_dot(d, {flat_, depth_}), dest);
    } catch (const std::runtime_error& e) {
      err << "blocksim draw: " << e.what() << "\n";
      return kExitSimulationFailed;
    }
    if (!d.problems.empty()) {  // drawn anyway: the picture shows what is wrong (a loop in red)
      err << d.problems.to_string(file_);
      err << "blocksim draw: wrote " << dest << "; the diagram has " << d.problems.size() << " problem(s)\n";
      return kExitBadInput;
    }
    out << "wrote " << dest << " (" << d.wiring.blocks.size() << " blocks)\n";
    return kExitOk;
  }

 private:
  std::string file_, out_;
  bool flat_ = false;
  int depth_ = -1;
};

}  // namespace

std::unique_ptr<Command> make_draw_command() { return std::make_unique<DrawCommand>(); }

}  // namespace blocksim
