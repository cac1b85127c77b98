// `blocksim blocks` and `blocksim schema`: the block types (and subsystem files) and the diagram schema.
#include <CLI/CLI.hpp>

#include "app/commands.hpp"
#include "app/commands/block_types.hpp"
#include "app/commands/command.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/core/registry.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/loader/schema.hpp"
#include "framework/solve/run_context.hpp"

namespace blocksim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

class BlocksCommand final : public Command {
 public:
  CLI::App* add_to(CLI::App& app) override {
    CLI::App* sub = app.add_subcommand("blocks", "list block types with their ports and parameters");
    CLI::Option* as_json = sub->add_flag("--json", json_, "machine-readable output");
    sub->add_flag("--markdown", markdown_, "the Markdown block reference (docs/reference/blocks.md)")
        ->excludes(as_json);
    sub->add_option("type", type_, "show only this block type");
    return sub;
  }

  bool takes_set() const override { return false; }

  int execute(CommandContext& ctx) override {
    const BlockRegistry& registry = ctx.registry;
    LoadOptions& load_options = ctx.load;
    std::ostream& out = ctx.out;
    std::ostream& err = ctx.err;
    if (type_.size() > 5 && type_.ends_with(".json")) {  // a subsystem file
      if (markdown_) throw InputError("--markdown writes the block types' reference; " + type_ + " is a file");
      LoadOptions lo = load_options;
      lo.as_subsystem = true;
      DiagramForDrawing d = load_for_drawing(type_, registry, lo);
      if (!d.problems.empty()) throw InputError(type_, d.problems);
      if (!d.spec.has_interface)
        throw InputError(type_ +
                         ": has no \"interface\", so it is a diagram, not a subsystem (blocksim check describes it)");
      print_type_entries(json::array({describe_subsystem(d, registry)}), json_, out);
      return kExitOk;
    }
    if (!type_.empty() && !registry.find(type_)) {
      err << "blocksim blocks: unknown block type \"" << type_ << "\"\n";
      return kExitBadInput;
    }
    if (markdown_)
      print_markdown_reference(describe_block_types(registry, type_), out);
    else
      print_block_types(registry, type_, json_, out);
    return kExitOk;
  }

 private:
  bool json_ = false, markdown_ = false;
  std::string type_;
};

class SchemaCommand final : public Command {
 public:
  CLI::App* add_to(CLI::App& app) override {
    return app.add_subcommand("schema",
                              "print the JSON Schema (draft 2020-12) of diagram files, "
                              "with every block type (and those of --plugin)");
  }

  bool takes_set() const override { return false; }

  int execute(CommandContext& ctx) override {
    ctx.out << diagram_schema(ctx.registry).dump(2) << "\n";
    return kExitOk;
  }
};

}  // namespace

std::unique_ptr<Command> make_schema_command() { return std::make_unique<SchemaCommand>(); }

std::unique_ptr<Command> make_blocks_command() { return std::make_unique<BlocksCommand>(); }

}  // namespace blocksim
