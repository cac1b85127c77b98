#include <csignal>
#include <iostream>

#include "app/commands.hpp"
#include "framework/simulator.hpp"

namespace {
extern "C" void on_signal(int) { blocksim::g_stop_requested.store(true); }
}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  return blocksim::blocksim_main(argc, argv, std::cout, std::cerr);
}
