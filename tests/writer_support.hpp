// The comparison the writer-thread tests share: one run evaluated inline (the reference)
// and the same run with its rows evaluated and recorded on a WriterThread.
#pragma once

#include <gtest/gtest.h>

#include <cstddef>
#include <optional>
#include <string>

#include "framework/solve/result_sink.hpp"
#include "framework/solve/writer_thread.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim::testing {

struct InlineAndThreaded {
  SimulationResult inline_run;     // simulate() evaluating every row on the solver's thread
  SimulationResult threaded;       // the same through a WriterThread (its status and stats)
  SimulationResult kept;           // the rows the WriterThread's inner sink received
  std::size_t rows_by_caller = 0;  // rows the solver's thread evaluated for the writer
};

// Runs `d` under `s` both ways. `share_after`: WriterThread::set_share_after (none: the
// WriterThread's own threshold).
inline InlineAndThreaded run_inline_and_threaded(const CompiledDiagram& d, const SimulationSettings& s,
                                                 std::optional<std::size_t> share_after = std::nullopt) {
  InlineAndThreaded r;
  r.inline_run = simulate(d, s);
  MemorySink memory(r.kept);
  WriterThread writer(memory);
  if (share_after) writer.set_share_after(*share_after);
  r.threaded = simulate(d, s, writer);
  r.rows_by_caller = writer.rows_evaluated_by_caller();
  return r;
}

// The writer kept what inline evaluation recorded, to the bit: the same failure (or none),
// row count, times, row kinds and values.
inline void expect_same_rows(const InlineAndThreaded& r, const std::string& what = "") {
  EXPECT_EQ(r.threaded.complete, r.inline_run.complete) << what;
  EXPECT_EQ(r.threaded.failure, r.inline_run.failure) << what;
  EXPECT_EQ(r.threaded.rows(), r.inline_run.rows()) << what;
  EXPECT_EQ(r.kept.times, r.inline_run.times) << what;
  EXPECT_EQ(r.kept.kinds, r.inline_run.kinds) << what;
  EXPECT_TRUE(r.kept.values == r.inline_run.values) << what << ": values differ between the writer thread and inline";
}

}  // namespace blocksim::testing
