// HDF5 results (Debian's libhdf5), written as the run goes. Layout:
//   /t                 float64 [rows]         the time of every row written
//   /event             uint8   [rows]         0 sample, 1 just before an event, 2 just after
//   /t_every_K         float64                times of signals decimated to every K-th row
//                                             (only when they have fewer rows than /t)
//   /signals/<name>    float64 [rows, width]  one per logged signal ("plant.y",
//                                             "controller/law.u" is in group controller)
// Every dataset is chunked (64 KiB chunks) and extensible; with a gzip level
// (RunDescription::hdf5_gzip_level, `"output": {"compression": "gzip"}`) also compressed
// with the shuffle and deflate filters, which every HDF5 reader has. Compression is off by
// default: zlib runs at about 60 MB/s on these signals, so at fine logging it would cost
// more than the simulation (see bench/README.md). Each signal has
// the attributes `time` (the path of its time vector), `every` and `columns`. The root has
// `blocksim_version`, `diagram` (name), `diagram_json` (the text loaded), `settings`
// (JSON), `complete` (0 until the run ends well), `reason` and, at the end, `stats` (the
// stats.json text).
//
// The file is flushed when it is created and then at most once a second: after the
// process is killed, it holds the rows up to the last flush and says "complete" = 0.
#pragma once

#include <filesystem>
#include <memory>

#include "framework/solve/result_sink.hpp"
#include "framework/output/run_description.hpp"

namespace blocksim {

class Hdf5Sink final : public ResultSink {
 public:
  Hdf5Sink(std::filesystem::path path, const RunDescription& description);  // OutputError
  ~Hdf5Sink() override;
  void begin(const LogLayout& layout) override;
  void write(const RowBlock& rows) override;
  void finish(const SimulationResult& r) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> p_;
};

}  // namespace blocksim
