// `blocksim sweep` and `blocksim sweep-merge`: the options and what they do (the sweep
// itself is framework/sweep/).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace blocksim {

class BlockRegistry;
class StopToken;
struct LoadOptions;

struct SweepCommand {
  CLI::App* sweep = nullptr;
  CLI::App* merge = nullptr;

  // Adds both subcommands to `app`; sweep and merge point at them.
  void add_to(CLI::App& app);
  // Runs whichever was chosen; returns the exit code.
  int execute(const BlockRegistry& registry, const LoadOptions& load, const StopToken& stop, std::ostream& out,
              std::ostream& err);

 private:
  int run_sweep_command(const BlockRegistry& registry, const LoadOptions& load, const StopToken& stop, std::ostream& out,
                        std::ostream& err);
  std::string diagram_, spec_file_, out_, shard_;
  int jobs_ = 0;
  bool resume_ = false, quiet_ = false, progress_ = false, plot_ = false;
  std::vector<std::string> grid_, random_, formats_;
  std::optional<long> samples_;
  std::optional<std::uint64_t> seed_;
  std::optional<std::string> keep_;
  std::vector<std::string> merge_dirs_;
  std::string merge_out_;
};

}  // namespace blocksim
