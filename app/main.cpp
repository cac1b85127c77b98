#include <csignal>
#include <iostream>

#include "app/commands.hpp"
#include "framework/solve/run_context.hpp"

namespace {
// Every run in flight watches this source; the handler only sets an atomic flag.
blocksim::StopSource g_stop;
extern "C" void on_signal(int) { g_stop.request_stop(); }
}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  // A file-size limit (ulimit -f) is a write failure like a full disk: the write returns
  // EFBIG and the run ends keeping its rows, instead of the process being killed mid-row.
  std::signal(SIGXFSZ, SIG_IGN);
  return blocksim::blocksim_main(argc, argv, std::cout, std::cerr, &g_stop);
}
