// A sweep: one diagram run many times with some of its values replaced, each run reduced
// to a row of metrics. What the sweep spec (a JSON file, or the --grid / --random options)
// says:
//
//   {
//     "blocksim_sweep": 1,
//     "diagram": "../diagrams/fig7_mismatch_estimator49.json",   (relative to the spec)
//     "set": {"simulation.output_interval": 1e-3},               (every run)
//     "grid": {"controller.L": [35, 70, 140],
//              "plant.Fc": {"from": 0, "to": 10, "num": 5}},
//     "random": {"plant.m2": {"uniform": [5, 8]}},
//     "samples": 100, "seed": 1,
//     "metrics": {"e_max": {"kind": "max_abs", "signal": "tracking_error.y", "window": [1, 5]}},
//     "keep": "summary"
//   }
//
// Runs. The grid axes make a Cartesian product (the first axis varies slowest, as nested
// loops in the order written); each grid point is run `samples` times (default 1), and
// run i is grid point i / samples. Run i draws its random values from streams of its own,
// seeded by (seed, i, axis), so a run's values depend on nothing else: not on --jobs, on
// shards or on the order runs finish in.
//
// An axis sets one parameter ("controller.L") or several at once, each an affine function
// of the axis value ("set": {"plant.m2": {"offset": 5, "scale": 1}, ...}): a payload
// that changes a link's mass, centre of mass and inertia together is one axis.
//
// A grid axis may list text instead of numbers ("simulation.solver": ["bdf", "adams", "rk4"],
// a sampling method, a file name): each run's parameter gets the text as it is. Such an
// axis's `values` are the positions 0, 1, ... of its `labels`, so every run still has one
// number per axis; the summary's column holds the text (a string dataset in summary.h5)
// and its plots put the texts at the x tics.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "framework/core/diagnostics.hpp"
#include "framework/loader/diagram_spec.hpp"

namespace blocksim {

inline constexpr int kSweepFormatVersion = 1;
inline constexpr long kMaxSweepRuns = 10'000'000;

// What an axis value sets: param = offset + scale * value (vectors: every element).
struct SweepTarget {
  std::string param;  // a --set name: "plant.m2", "controller/law.K1", "simulation.t_final"
  double offset = 0.0, scale = 1.0;
};

enum class Distribution { uniform, normal, lognormal };

struct SweepAxis {
  std::string name;                  // the summary's column
  std::vector<SweepTarget> targets;  // at least one
  std::vector<double> values;        // grid axes (a text axis: 0, 1, ..., n - 1)
  std::vector<std::string> labels;   // a text axis: its values
  bool random = false;               // random axes: the distribution and its two numbers
  Distribution dist = Distribution::uniform;
  double a = 0.0, b = 0.0;  // uniform [a, b); normal mean a, std b; lognormal mu a, sigma b
  std::string where;        // for messages: "/grid/controller.L", "--grid"

  bool text() const { return !labels.empty(); }
  // What target t of this axis is set to when the axis has value v: the text at position v
  // (a text axis), offset + scale * v otherwise (whole numbers as JSON integers).
  nlohmann::json value_json(const SweepTarget& t, double v) const;
  // The value v as the summary and messages show it: the text, or the number.
  std::string value_text(double v) const;
};

enum class MetricKind { max_abs, max, min, mean, rms, at, final_value, settling_time };

struct MetricSpec {
  std::string name;
  MetricKind kind = MetricKind::max_abs;
  std::string signal;  // "block.port" (every element: a column each) or "block.port[i]"
  double from = -std::numeric_limits<double>::infinity();  // window
  double to = std::numeric_limits<double>::infinity();
  double time = 0.0;  // at
  double band = 0.0;  // settling_time: |x - target| <= band from the settling time on
  double target = 0.0;
  std::string where;
};

struct SweepSpec {
  std::string file;           // the spec file ("" when every axis came from options)
  std::filesystem::path dir;  // its folder (a relative "diagram" is relative to it)
  std::string diagram;        // as given in the spec ("" when none)
  std::vector<ValueOverride> set;
  std::vector<SweepAxis> grid, random;
  long samples = 1;
  bool samples_given = false;
  std::uint64_t seed = 0;
  std::vector<MetricSpec> metrics;
  bool keep_signals = false;         // "keep": "signals": every run's results folder under runs/
  std::vector<std::string> formats;  // of those folders (default csv)

  long grid_points() const;
  long total_runs() const;
  // The axis values of run i: grid axes, then random axes.
  std::vector<double> values(long run) const;
  // Axis k of the values(): grid axes, then random axes.
  const SweepAxis& axis(std::size_t k) const { return k < grid.size() ? grid[k] : random[k - grid.size()]; }
  // Every override of run i: "set", then each axis's targets.
  std::vector<ValueOverride> overrides(long run) const;
  // The spec as JSON, every shorthand written out (sweep.json records it; a --resume and a
  // merge compare it).
  nlohmann::json to_json() const;
};

// Reads and checks a spec file; problems go to diags with their JSON paths.
SweepSpec read_sweep_spec(const std::string& path, Diagnostics& diags);
SweepSpec parse_sweep_spec(const nlohmann::json& j, const std::string& file, Diagnostics& diags);

// Command-line axes: "NAME=V1,V2,..." or "NAME=FROM:TO:NUM" (grid; values that are not all
// numbers make a text axis, "simulation.solver=bdf,adams"), "NAME=uniform:A:B",
// "NAME=normal:MEAN:STD", "NAME=lognormal:MU:SIGMA" (random). Throw InputError.
SweepAxis parse_grid_option(const std::string& arg);
SweepAxis parse_random_option(const std::string& arg);
// --metric NAME=KIND:SIGNAL[,window=FROM:TO][,time=T][,band=B][,target=X]: a metric as the
// spec's "metrics" give it, checked the same way (InputError naming the option).
MetricSpec parse_metric_option(const std::string& arg);
// Checks the spec as a whole after options were added (names unique, samples with random
// axes, the number of runs); problems go to diags.
void check_sweep_spec(const SweepSpec& spec, Diagnostics& diags);

const char* metric_kind_name(MetricKind k);

// An axis value as the JSON value an override gets: whole numbers as integers.
nlohmann::json axis_value_json(double v);

}  // namespace blocksim
