// libFuzzer target: arbitrary bytes through the diagram loader and validator. Whatever the
// input, loading must end in a diagram or an InputError -- never a crash, a hang, a leak
// or undefined behaviour (the target is built with ASan and UBSan).
//
// One input may be several files: the parts between lines "#FILE" are written to
// fuzz.json (the diagram loaded), s1.json, s2.json and sub/s3.json in a private folder,
// so diagrams that use each other as subsystems (with parameter overrides, interfaces,
// cycles, deep chains) and their plugin lists are fuzzed too. The folder also holds
// p.so (a text file, not a library), dir.so/ (a folder) and fifo.json (a FIFO), for plugin
// and subsystem paths that must be refused cleanly.
#include <sys/stat.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "blocks/standard_blocks.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/run_context.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path& folder() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("blocksim_fuzz_" + std::to_string(::getpid()));
    fs::create_directories(d / "sub");
    fs::create_directories(d / "dir.so");
    std::ofstream(d / "p.so") << "not a shared library\n";
    ::mkfifo((d / "fifo.json").c_str(), 0600);
    return d;
  }();
  return dir;
}

void write_file(const fs::path& p, std::string_view text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const blocksim::BlockRegistry registry = [] {
    blocksim::BlockRegistry r;
    blocksim::register_standard_blocks(r);
    return r;
  }();
  static const char* const kFiles[] = {"fuzz.json", "s1.json", "s2.json", "sub/s3.json"};
  const fs::path& dir = folder();
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::string_view sep = "\n#FILE\n";
  std::size_t begin = 0;
  for (std::size_t i = 0; i < std::size(kFiles); ++i) {
    const std::size_t end = begin > input.size() ? input.size() : std::min(input.find(sep, begin), input.size());
    write_file(dir / kFiles[i], begin < input.size() ? input.substr(begin, end - begin) : std::string_view());
    begin = end + sep.size();
  }
  try {
    blocksim::LoadOptions options;
    options.max_blocks = 20000;  // the loader's limits are what is fuzzed, not the machine's memory
    blocksim::LoadedDiagram d = blocksim::load_diagram((dir / "fuzz.json").string(), registry, options);
    // A loaded diagram can be evaluated once at its initial state.
    Eigen::VectorXd x(d.diagram->size()), xd(d.diagram->size());
    d.diagram->initial_state(x);
    blocksim::RunContext run(*d.diagram);
    run.rhs(0.0, x.data(), xd.data());
    (void)blocksim::flattened_diagram_json(d.spec, d.spec.simulation).dump();
  } catch (const blocksim::InputError&) {
  }
  return 0;
}
