#include "app/external_tool.hpp"

#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

extern char** environ;

namespace blocksim {

namespace {
const std::atomic<bool>* g_stop = nullptr;
}  // namespace

void set_external_tool_stop(const std::atomic<bool>* flag) { g_stop = flag; }

void run_external_tool(const std::vector<std::string>& args, const std::string& missing) {
  if (args.empty()) throw std::runtime_error("no program to run");
  int out[2];
  if (pipe(out) != 0) throw std::runtime_error("cannot start " + args[0] + ": pipe failed");
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, out[1], 1);
  posix_spawn_file_actions_adddup2(&fa, out[1], 2);
  posix_spawn_file_actions_addclose(&fa, out[0]);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc_spawn = posix_spawnp(&pid, args[0].c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  close(out[1]);
  if (rc_spawn != 0) {
    close(out[0]);
    if (rc_spawn == ENOENT) throw std::runtime_error(args[0] + " was not found; " + missing);
    throw std::runtime_error("cannot start " + args[0] + ": " + std::strerror(rc_spawn));
  }
  // Its output is read until it closes it, in slices of 100 ms, so that a stop request is
  // seen while it runs (a signal handler only sets a flag; the read would go on).
  std::string output;
  char buf[512];
  bool stopped = false;
  for (;;) {
    if (g_stop && g_stop->load(std::memory_order_relaxed)) {
      stopped = true;
      ::kill(pid, SIGTERM);
      break;
    }
    pollfd p{out[0], POLLIN, 0};
    const int ready = ::poll(&p, 1, 100);
    if (ready < 0 && errno == EINTR) continue;
    if (ready == 0) continue;
    const ssize_t n = read(out[0], buf, sizeof buf);
    if (n > 0)
      output.append(buf, static_cast<std::size_t>(n));
    else if (n < 0 && errno == EINTR)
      continue;
    else
      break;
  }
  close(out[0]);
  int status = 0;
  if (stopped) {
    // A second to end on SIGTERM, then SIGKILL: the program never outlives the stop.
    for (int i = 0; i < 10; ++i) {
      if (waitpid(pid, &status, WNOHANG) == pid) break;
      ::usleep(100000);
      if (i == 9) {
        ::kill(pid, SIGKILL);
        while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
        }
      }
    }
    throw std::runtime_error("stopped: " + args[0] + " was interrupted (SIGINT or SIGTERM) and ended");
  }
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
    std::string cmd;
    for (const auto& a : args) cmd += (cmd.empty() ? "" : " ") + a;
    throw std::runtime_error(args[0] + " failed (" + cmd + "):\n" + output);
  }
}

}  // namespace blocksim
