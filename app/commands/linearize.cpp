// `blocksim linearize`: a linear model of the closed loop about a point of its run, its poles and Bode plots.
#include <CLI/CLI.hpp>

#include <filesystem>
#include <sstream>

#include "app/commands.hpp"
#include "app/commands/command.hpp"
#include "app/commands/settings_overrides.hpp"
#include "app/plot.hpp"
#include "framework/analysis/linear_model_files.hpp"
#include "framework/analysis/linearize.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/core/registry.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/output/safe_files.hpp"
#include "framework/solve/run_context.hpp"

namespace blocksim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

class LinearizeCommand final : public Command {
 public:
  CLI::App* add_to(CLI::App& app) override {
    CLI::App* sub = app.add_subcommand("linearize",
                                       "linear model A, B, C, D of the closed loop about a point of its run, "
                                       "with its poles and the blocks they belong to");
    sub->add_option("diagram", file_, "diagram JSON file")->required();
    sub->add_option("--at", at_,
                    "the time to linearize at: the diagram runs to it first (default: t_start, the initial state)");
    sub->add_option(
           "--inputs", inputs_,
           "signals cut open as inputs (block.port or block.port[i]); their perturbation reaches everything downstream")
        ->allow_extra_args(true);
    sub->add_option("--outputs", outputs_, "signals taken as outputs (block.port or block.port[i])")
        ->allow_extra_args(true);
    sub->add_option("--out,-o", out_, "write linearization.json (t, state/input/output names, A, B, C, D, modes) here");
    sub->add_flag("--json", json_, "print the JSON instead of the text report");
    sub->add_flag("--trim", trim_,
                  "linearize about an equilibrium: Newton on dx/dt = 0 from the point (--at, --state), time, modes and "
                  "sources held");
    sub->add_option("--state", state_, "linearize about this state (all states, in the order of the report)")
        ->allow_extra_args(true);
    sub->add_flag(
        "--bode", bode_,
        "frequency response of every input -> output pair, with gain and phase margins (writes bode.csv with --out)");
    sub->add_option(
           "--format,-f", formats_,
           "with --out: linearization.json always, and linearization.mat (mat) and/or linearization.h5 (hdf5); "
           "several with commas")
        ->delimiter(',')
        ->check(CLI::IsMember({"json", "mat", "hdf5"}));
    sub->add_flag("--plot", plot_, "with --bode and --out: also draw bode.png (needs gnuplot)");
    sub->add_option("--omega", omega_,
                    "FROM TO [POINTS]: the Bode frequencies [rad/s], log-spaced (default 1e-2 1e4 400)")
        ->expected(2, 3);
    overrides_.add_to(*sub);
    return sub;
  }

  int execute(CommandContext& ctx) override {
    const BlockRegistry& registry = ctx.registry;
    LoadOptions& load_options = ctx.load;
    std::ostream& out = ctx.out;
    std::ostream& err = ctx.err;
    LoadedDiagram d = load_diagram(file_, registry, load_options);
    const SimulationSettings settings = overrides_.applied_to(d.spec.simulation, file_);
    const double at = at_.value_or(settings.t_start);
    if (!(at >= settings.t_start && at <= settings.t_final))
      throw InputError("--at: " + fmt_number(at) + " is outside [t_start, t_final] = [" + fmt_number(settings.t_start) +
                       ", " + fmt_number(settings.t_final) + "]");
    const auto inputs = resolve_scalar_signals(*d.diagram, inputs_, "--inputs");
    const auto outputs = resolve_scalar_signals(*d.diagram, outputs_, "--outputs");
    LinearModel model;
    try {
      OperatingPoint point;
      point.trim = trim_;
      if (!state_.empty())
        point.state = Eigen::Map<const Eigen::VectorXd>(state_.data(), static_cast<Eigen::Index>(state_.size()));
      model = linearize_at(*d.diagram, settings, at, inputs, outputs, point);
    } catch (const SimulationError& e) {
      err << "blocksim linearize: " << file_ << ": " << e.what() << "\n";
      return kExitSimulationFailed;
    }
    json j = model.to_json();
    std::string bode_text;
    bool plot_failed = false;
    if (bode_) {
      if (inputs.empty() || outputs.empty()) throw InputError("--bode needs --inputs and --outputs");
      const std::vector<double> omega =
          log_frequencies(omega_.empty() ? 1e-2 : omega_[0], omega_.size() < 2 ? 1e4 : omega_[1],
                          omega_.size() < 3 ? 400 : static_cast<int>(omega_[2]));
      std::vector<FrequencyResponse> frs;
      for (int o = 0; o < static_cast<int>(outputs.size()); ++o)
        for (int i = 0; i < static_cast<int>(inputs.size()); ++i) frs.push_back(frequency_response(model, i, o, omega));
      std::ostringstream text, csv;
      auto csv_field = [](const std::string& f) {  // RFC 4180 quoting
        if (f.find_first_of(",\"\n\r") == std::string::npos) return f;
        std::string q = "\"";
        for (char c : f) q += c == '"' ? std::string("\"\"") : std::string(1, c);
        return q + "\"";
      };
      csv << "omega";
      text << "frequency response (" << fmt_number(omega.front()) << " to " << fmt_number(omega.back()) << " rad/s):\n";
      json margins = json::array();
      for (const auto& fr : frs) {
        const std::string pair = fr.input + " -> " + fr.output;
        csv << "," << csv_field("mag_db " + pair) << "," << csv_field("phase_deg " + pair);
        auto opt = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
        margins.push_back({{"input", fr.input},
                           {"output", fr.output},
                           {"gain_crossover", opt(fr.gain_crossover)},
                           {"phase_margin_deg", opt(fr.phase_margin_deg)},
                           {"phase_crossover", opt(fr.phase_crossover)},
                           {"gain_margin_db", opt(fr.gain_margin_db)}});
        text << "  " << pair << ": ";
        if (fr.phase_margin_deg)
          text << "phase margin " << fmt_number(*fr.phase_margin_deg) << " deg at " << fmt_number(*fr.gain_crossover)
               << " rad/s";
        else
          text << "no gain crossover";
        text << "; ";
        if (fr.gain_margin_db)
          text << "gain margin " << fmt_number(*fr.gain_margin_db) << " dB at " << fmt_number(*fr.phase_crossover)
               << " rad/s";
        else
          text << "no phase crossover";
        text << "\n";
      }
      csv << "\n";
      for (std::size_t k = 0; k < omega.size(); ++k) {
        csv << fmt_number(omega[k]);
        for (const auto& fr : frs) csv << "," << fmt_number(fr.magnitude_db[k]) << "," << fmt_number(fr.phase_deg[k]);
        csv << "\n";
      }
      j["margins"] = margins;
      bode_text = text.str();
      if (!out_.empty()) {
        fs::create_directories(out_);
        write_file_atomically(fs::path(out_) / "bode.csv", csv.str());
        if (plot_) {
          std::vector<std::string> pairs;
          for (const auto& fr : frs) pairs.push_back(fr.input + " -> " + fr.output);
          try {
            bode_text += "plot: " + make_bode_plot(fs::path(out_) / "bode.csv", pairs, out_).string() + "\n";
          } catch (const std::exception& e) {
            err << "blocksim linearize: plotting failed: " << e.what() << "\n";
            plot_failed = true;
          }
        }
      }
    } else if (plot_) {
      throw InputError("--plot draws the Bode plot: it needs --bode and --out");
    }
    if (plot_ && out_.empty()) throw InputError("--plot draws the Bode plot: it needs --bode and --out");
    if (!formats_.empty() && out_.empty()) throw InputError("--format writes files: it needs --out");
    std::vector<fs::path> written;
    if (!out_.empty()) {
      fs::create_directories(out_);
      write_file_atomically(fs::path(out_) / "linearization.json", j.dump(2) + "\n");
      written.push_back(fs::path(out_) / "linearization.json");
      for (const auto& f : formats_) {
        if (f == "mat") write_linear_model_mat(model, written.emplace_back(fs::path(out_) / "linearization.mat"));
        if (f == "hdf5") write_linear_model_hdf5(model, written.emplace_back(fs::path(out_) / "linearization.h5"));
      }
    }
    out << (json_ ? j.dump(2) + "\n" : model.to_text() + bode_text);
    if (!json_)
      for (const auto& w : written) out << "wrote " << w.string() << "\n";
    if (plot_failed) return kExitSimulationFailed;
    return kExitOk;
  }

 private:
  std::string file_, out_;
  std::optional<double> at_;
  std::vector<std::string> inputs_, outputs_;
  bool json_ = false;
  SettingsOverrides overrides_;
  bool trim_ = false, bode_ = false;
  std::vector<double> state_, omega_;
  bool plot_ = false;
  std::vector<std::string> formats_;
};

}  // namespace

std::unique_ptr<Command> make_linearize_command() { return std::make_unique<LinearizeCommand>(); }

}  // namespace blocksim
