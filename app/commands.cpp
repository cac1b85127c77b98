#include "app/commands.hpp"

#include <CLI/CLI.hpp>

#include <cctype>
#include <cmath>
#include <sstream>

#include "app/commands/command.hpp"
#include "app/external_tool.hpp"
#include "blocks/standard_blocks.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/core/plugin.hpp"
#include "framework/core/registry.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/loader/overrides.hpp"
#include "framework/solve/run_context.hpp"

namespace blocksim {

std::vector<std::unique_ptr<Command>> all_commands() {
  std::vector<std::unique_ptr<Command>> c;
  c.push_back(make_run_command());
  c.push_back(make_check_command());
  c.push_back(make_signals_command());
  c.push_back(make_draw_command());
  c.push_back(make_plot_command());
  c.push_back(make_compare_command());
  c.push_back(make_stiffness_command());
  c.push_back(make_check_jacobian_command());
  c.push_back(make_stability_command());
  c.push_back(make_linearize_command());
  c.push_back(make_sweep_command());
  c.push_back(make_sweep_merge_command());
  c.push_back(make_blocks_command());
  c.push_back(make_schema_command());
  return c;
}

namespace {

// The first option value of the parsed command that is a number but not a finite one
// ("nan", "inf", "-inf", "1e999"), as a message naming the option; "" when there is none.
// No option of blocksim's takes a non-finite number, and a NaN passes every range check
// (each comparison with it is false), so they are refused here, once for every option.
std::string non_finite_option(const CLI::App& app) {
  std::vector<const CLI::App*> apps = {&app};
  for (const CLI::App* sc : app.get_subcommands()) apps.push_back(sc);
  for (const CLI::App* a : apps)
    for (const CLI::Option* o : a->get_options()) {
      if (o->count() == 0 || o->get_name() == "--set") continue;  // --set NAME=VALUE: checked with the diagram
      for (const std::string& r : o->results()) {
        std::stringstream ss(r);
        for (std::string v; std::getline(ss, v, ',');) {
          while (!v.empty() && std::isspace(static_cast<unsigned char>(v.front()))) v.erase(v.begin());
          while (!v.empty() && std::isspace(static_cast<unsigned char>(v.back()))) v.pop_back();
          if (v.empty()) continue;
          char* end = nullptr;
          const double d = std::strtod(v.c_str(), &end);
          if (end == v.c_str() + v.size() && !std::isfinite(d))
            return o->get_name() + ": must be a finite number, got " + safe_snippet(v, 40);
        }
      }
    }
  return "";
}

// Forwards what is written to another stream with control characters escaped ("\x1b"):
// names and keys from a diagram reach the messages, and an ESC or BEL from there must not
// act on the user's terminal. Newline, tab and carriage return (the progress line) pass.
class EscapingBuf final : public std::streambuf {
 public:
  explicit EscapingBuf(std::ostream& to) : to_(to) {}

 protected:
  int_type overflow(int_type c) override {
    if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
    put(traits_type::to_char_type(c));
    return c;
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    for (std::streamsize i = 0; i < n; ++i) put(s[i]);
    return n;
  }
  int sync() override {
    to_.flush();
    return to_ ? 0 : -1;
  }

 private:
  void put(char ch) {
    const auto u = static_cast<unsigned char>(ch);
    if ((u < 0x20 && ch != '\n' && ch != '\t' && ch != '\r') || u == 0x7f) {
      static const char* const hex = "0123456789abcdef";
      const char esc[4] = {'\\', 'x', hex[u >> 4], hex[u & 15]};
      to_.write(esc, 4);
    } else {
      to_.put(ch);
    }
  }
  std::ostream& to_;
};

// The options every command that loads diagrams takes, filled by the parser.
struct CommonOptions {
  std::vector<std::string> plugins, plugin_path, include_paths, sets;

  void add_plugin_options(CLI::App* sub) {
    sub->add_option("--plugin", plugins,
                    "load block types from this shared library file (repeatable; a file name not found from "
                    "here is looked up in the plugin path); it stands in for a diagram's plugin of that file name")
        ->allow_extra_args(false);  // one path per --plugin: a positional after it stays positional
    sub->add_option("--plugin-path", plugin_path,
                    "a folder plugins are looked up in by file name, for --plugin and a diagram's \"plugins\" "
                    "(repeatable; before those of BLOCKSIM_PLUGIN_PATH, colon-separated)")
        ->allow_extra_args(false);
    sub->add_option("--include-path,-I", include_paths,
                    "a folder subsystem files may also come from (repeatable; default: only the diagram's folder)")
        ->allow_extra_args(false);
  }
  void add_set_option(CLI::App* sub) {
    sub->add_option("--set", sets,
                    "NAME=VALUE: replace a value of the diagram (repeatable): block.param, instance.param, "
                    "instance/block.param, simulation.key; VALUE is JSON ([0.1,0], 2e6) or else a string")
        ->allow_extra_args(false);
  }
};

// "unknown command" with the list of commands the parser knows; "" when argv[1] is one.
std::string unknown_command(const CLI::App& app, int argc, const char* const* argv) {
  if (argc < 2 || argv[1][0] == '-') return "";
  std::string names;
  for (const CLI::App* sub : app.get_subcommands({})) {
    if (sub->get_name() == argv[1]) return "";
    names += (names.empty() ? "" : ", ") + sub->get_name();
  }
  return std::string("unknown command \"") + argv[1] + "\" (commands: " + names + "; see blocksim --help)";
}

int blocksim_command(int argc, const char* const* argv, std::ostream& out, std::ostream& err,
                     const StopSource* stop_source) {
  const StopToken stop = stop_source ? StopToken(*stop_source) : StopToken();
  CLI::App app{
      "blocksim: block-diagram simulation with SUNDIALS CVODE\n"
      "Diagrams are JSON files (see README.md, \"Diagram format\").",
      "blocksim"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("blocksim ") + BLOCKSIM_VERSION);

  CommonOptions common;
  const std::vector<std::unique_ptr<Command>> commands = all_commands();
  std::vector<CLI::App*> subs;
  for (const auto& c : commands) {
    CLI::App* sub = subs.emplace_back(c->add_to(app));
    if (c->takes_plugins()) common.add_plugin_options(sub);
    if (c->takes_set()) common.add_set_option(sub);
  }
  if (const std::string unknown = unknown_command(app, argc, argv); !unknown.empty()) {
    err << "blocksim: " << unknown << "\n";
    return kExitBadInput;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    std::ostringstream o, eo;
    const int code = app.exit(e, o, eo);
    out << o.str();
    // The option parser's message says what is wrong; say which command said it.
    std::string prefix = "blocksim";
    for (const auto* sc : app.get_subcommands()) prefix += " " + sc->get_name();
    err << (code != 0 && !eo.str().empty() ? prefix + ": " : "") << eo.str();
    return code == 0 ? kExitOk : kExitBadInput;
  }

  if (const std::string bad = non_finite_option(app); !bad.empty()) {
    err << "blocksim: " << bad << "\n";
    return kExitBadInput;
  }

  try {
    BlockRegistry registry;
    register_standard_blocks(registry);
    LoadOptions load_options;
    load_options.stop = stop;
    for (const auto& p : common.include_paths) load_options.include_paths.emplace_back(p);
    for (const auto& a : common.sets) load_options.set.push_back(parse_override(a));
    for (const auto& p : common.plugin_path) load_options.plugin_path.emplace_back(p);
    for (const auto& p : plugin_path_from_environment()) load_options.plugin_path.push_back(p);
    for (auto& p : common.plugins)
      if (const std::string found = find_plugin(p, std::filesystem::path(), load_options.plugin_path); !found.empty())
        p = found;
    for (const auto& p : common.plugins) load_plugin(p, registry);
    CommandContext ctx{registry, load_options, common.plugins, stop, out, err};
    for (std::size_t i = 0; i < commands.size(); ++i)
      if (*subs[i]) return commands[i]->execute(ctx);
  } catch (const InputError& e) {
    err << e.what();
    return kExitBadInput;
  } catch (const Interrupted& e) {
    err << "blocksim: " << e.what() << "\n";
    return kExitSimulationFailed;
  } catch (const std::bad_alloc&) {
    err << "blocksim: out of memory (is a limit set with ulimit -v, or is the diagram very large?)\n";
    return kExitSimulationFailed;
  } catch (const std::exception& e) {
    err << "blocksim: error: " << e.what() << "\n";
    return kExitSimulationFailed;
  }
  return kExitOk;
}

}  // namespace

int blocksim_main(int argc, const char* const* argv, std::ostream& out, std::ostream& raw_err,
                  const StopSource* stop_source) {
  EscapingBuf buf(raw_err);
  std::ostream err(&buf);
  // gnuplot and dot are stopped with the run (external_tool.hpp).
  set_external_tool_stop(stop_source ? stop_source->flag() : nullptr);
  const int rc = blocksim_command(argc, argv, out, err, stop_source);
  set_external_tool_stop(nullptr);
  err.flush();
  return rc;
}

}  // namespace blocksim
