// Stop requests: what a SIGINT or SIGTERM handler sets, and what a simulation, a load or
// an external program's wait watches.
#pragma once

#include <atomic>
#include <stdexcept>
#include <string>

namespace blocksim {

// Asks running work (simulations, loading) to stop. request_stop() is async-signal-safe
// (one lock-free atomic store), so a SIGINT handler may call it.
class StopSource {
 public:
  void request_stop() { flag_.store(true, std::memory_order_relaxed); }
  void reset() { flag_.store(false, std::memory_order_relaxed); }
  bool stop_requested() const { return flag_.load(std::memory_order_relaxed); }
  const std::atomic<bool>* flag() const { return &flag_; }

 private:
  std::atomic<bool> flag_{false};
  static_assert(std::atomic<bool>::is_always_lock_free);
};

// What a simulation or a load watches: a StopSource's flag, or nothing (never stops).
class StopToken {
 public:
  StopToken() = default;
  StopToken(const StopSource& s) : flag_(s.flag()) {}  // NOLINT: implicit on purpose
  bool stop_requested() const { return flag_ && flag_->load(std::memory_order_relaxed); }

 private:
  const std::atomic<bool>* flag_ = nullptr;
};

// Thrown when a stop request ends work that is not a simulation (a simulation stops with
// its rows instead): loading a diagram. Exit code 1.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws Interrupted ("stopped (SIGINT or SIGTERM) while <what>") when a stop is requested.
inline void throw_if_stopped(const StopToken& stop, const char* what) {
  if (stop.stop_requested()) throw Interrupted(std::string("stopped (SIGINT or SIGTERM) while ") + what);
}

}  // namespace blocksim
