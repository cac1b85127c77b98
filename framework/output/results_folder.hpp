// A results folder: one run, whole, with stats.json saying whether it completed.
//
//   diagram.json   the diagram text as it was loaded
//   stats.json     written first with "complete": false ("running": true), replaced
//                  atomically at the end with the outcome and the solver statistics
//   signals.csv / signals.h5 / signals.mat   the rows, in the formats asked for
//   final_state.json   where the run ended, by block (framework/solve/saved_state.hpp)
//   *.png          plots (`run --plot`)
//
// A run takes the folder's lock (.blocksim.lock, flock(2): released even when the process
// is killed), so a second run into the same folder at once is refused instead of mixing
// files. It then removes what the previous run wrote there -- the files listed in its
// .blocksim-manifest, and only those -- so no file of an older run stays beside the new
// one. A file at one of the names this run writes that no manifest lists (a user's own
// signals.csv, a link) makes the folder refused; so does a sweep's folder (sweep.json).
// Every file is created new (safe_files.hpp): no existing file or link is written through.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "framework/solve/result_sink.hpp"
#include "framework/output/run_description.hpp"
#include "framework/output/safe_files.hpp"
#include "framework/solve/writer_thread.hpp"

namespace blocksim {

class ResultsFolder {
 public:
  // Creates and locks `dir`, clears the previous run's files, writes diagram.json and the
  // first stats.json, and opens the result files. Throws OutputError.
  ResultsFolder(std::filesystem::path dir, RunDescription description);
  ~ResultsFolder();
  ResultsFolder(const ResultsFolder&) = delete;
  ResultsFolder& operator=(const ResultsFolder&) = delete;

  // The files of the chosen formats, evaluated and written on a thread of their own
  // (writer_thread.hpp); `progress`, if given, gets the progress reports.
  ResultSink& sink(ResultSink* progress = nullptr);
  // Another sink for the same rows (a sweep's metrics), fed on the writer thread after the
  // files; before sink() is first called.
  void add_sink(ResultSink& s) { list_.add(s); }
  // A file this run wrote besides the standard ones (a plot), for the manifest.
  void add_file(const std::string& name);
  // Writes final_state.json and stats.json. A results file a failed write left unreadable
  // (an HDF5 file whose close failed, a MAT file cut short; a CSV file is cut back to whole
  // rows by its sink) is removed and said in stats.json's reason. Returns the results files
  // there are.
  std::vector<std::string> finish(const SimulationResult& r);
  const std::filesystem::path& dir() const { return dir_; }

 private:
  void write_manifest();
  std::filesystem::path dir_;
  RunDescription desc_;
  std::unique_ptr<FolderLock> lock_;
  std::vector<std::string> files_;
  std::vector<std::unique_ptr<ResultSink>> file_sinks_;
  SinkList list_;
  std::unique_ptr<WriterThread> writer_;
};

}  // namespace blocksim
