#include "framework/output/progress_sink.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace blocksim {

namespace {
std::string seconds(double s) {
  char buf[32];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%.1f s", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s / 60), static_cast<int>(s) % 60);
  else
    std::snprintf(buf, sizeof buf, "%dh%02dm", static_cast<int>(s / 3600), static_cast<int>(s / 60) % 60);
  return buf;
}
}  // namespace

std::string ProgressSink::format(const RunProgress& p) {
  const double span = p.t_final - p.t_start, done = p.t - p.t_start;
  const double frac = span > 0 ? std::clamp(done / span, 0.0, 1.0) : 1.0;
  char buf[256];
  std::snprintf(buf, sizeof buf, "t = %.6g / %.6g s  %3.0f%%  steps %ld  events %ld  wall %s", p.t, p.t_final,
                100 * frac, p.steps, p.events, seconds(p.wall).c_str());
  std::string line = buf;
  if (frac > 0 && frac < 1) line += "  ETA " + seconds(p.wall * (1 - frac) / frac);
  return line;
}

void ProgressSink::progress(const RunProgress& p) {
  if (p.wall < delay_ || p.wall - last_ < 0.2) return;
  last_ = p.wall;
  std::string line = (label_.empty() ? "" : label_ + ": ") + format(p);
  const std::size_t n = line.size();
  if (line.size() < width_) line.append(width_ - line.size(), ' ');  // cover a longer old line
  width_ = n;
  out_ << '\r' << line << std::flush;
  ++drawn_;
}

void ProgressSink::finish(const SimulationResult&) {
  if (drawn_ == 0) return;
  out_ << '\r' << std::string(width_, ' ') << '\r' << std::flush;
}

}  // namespace blocksim
