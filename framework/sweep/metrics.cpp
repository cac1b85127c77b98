#include "framework/sweep/metrics.hpp"

#include <algorithm>
#include <cmath>

#include "framework/core/diagnostics.hpp"

namespace blocksim {

namespace {

// The columns of `signal` among `columns`: "block.port" -> every "block.port[i]";
// "block.port[i]" -> that one. Empty when there is none.
std::vector<int> signal_columns(const std::string& signal, const std::vector<std::string>& columns) {
  std::vector<int> out;
  const bool element = signal.find('[') != std::string::npos;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const std::string& col = columns[c];
    if (element
            ? col == signal
            : (col.size() > signal.size() && col.compare(0, signal.size(), signal) == 0 && col[signal.size()] == '['))
      out.push_back(static_cast<int>(c));
  }
  return out;
}

}  // namespace

std::vector<const MetricSpec*> metrics_without_signal(const std::vector<MetricSpec>& metrics,
                                                      const std::vector<std::string>& columns) {
  std::vector<const MetricSpec*> bad;
  for (const auto& m : metrics)
    if (signal_columns(m.signal, columns).empty()) bad.push_back(&m);
  return bad;
}

std::string missing_signal_message(const MetricSpec& m) {
  return "metric \"" + m.name + "\": the diagram has no signal \"" + m.signal +
         "\" (`blocksim signals DIAGRAM` lists the logged ones; an element is block.port[i], from 0)";
}

std::vector<std::string> metric_columns(const std::vector<MetricSpec>& metrics,
                                        const std::vector<std::string>& columns) {
  if (const auto bad = metrics_without_signal(metrics, columns); !bad.empty())
    throw InputError(bad.front()->where + ": " + missing_signal_message(*bad.front()));
  std::vector<std::string> out;
  for (const auto& m : metrics) {
    const auto cols = signal_columns(m.signal, columns);
    if (cols.size() == 1)
      out.push_back(m.name);
    else
      for (std::size_t i = 0; i < cols.size(); ++i) out.push_back(m.name + "[" + std::to_string(i) + "]");
  }
  return out;
}

void MetricsSink::begin(const LogLayout& layout) {
  acc_.clear();
  for (const auto& m : metrics_)
    for (int c : signal_columns(m.signal, layout.columns)) {
      Acc a;
      a.m = &m;
      a.column = c;
      acc_.push_back(a);
    }
}

void MetricsSink::add(Acc& a, double t, double x) {
  const MetricSpec& m = *a.m;
  if (m.kind == MetricKind::at) {  // independent of the window
    if (a.done) return;
    if (t == m.time)
      a.value = x;  // a later row at the same time (after an event) wins
    else if (t > m.time) {
      if (std::isnan(a.value) && a.have_prev && a.t_prev < m.time)
        a.value = a.x_prev + (x - a.x_prev) * (m.time - a.t_prev) / (t - a.t_prev);
      a.done = true;
    }
    a.t_prev = t;
    a.x_prev = x;
    a.have_prev = true;
    return;
  }
  if (t < m.from || t > m.to) return;
  if (a.n == 0) a.t_first = t;
  ++a.n;
  switch (m.kind) {
    case MetricKind::max_abs:
      a.value = a.n == 1 ? std::abs(x) : std::max(a.value, std::abs(x));
      break;
    case MetricKind::max:
      a.value = a.n == 1 ? x : std::max(a.value, x);
      break;
    case MetricKind::min:
      a.value = a.n == 1 ? x : std::min(a.value, x);
      break;
    case MetricKind::mean:
    case MetricKind::rms: {
      const double y = m.kind == MetricKind::rms ? x * x : x;
      if (a.have_prev) a.integral += 0.5 * (t - a.t_prev) * (y + a.x_prev);
      a.x_prev = y;
      break;
    }
    case MetricKind::final_value:
      a.value = x;
      break;
    case MetricKind::settling_time:
      if (std::abs(x - m.target) > m.band) {
        a.outside_now = true;
        a.last_outside = t;
      } else if (a.outside_now || a.n == 1) {
        a.outside_now = false;
        a.value = t;  // inside from here on, unless a later row leaves the band
      }
      break;
    case MetricKind::at:
      break;
  }
  a.t_prev = t;
  a.have_prev = true;
}

void MetricsSink::write(const RowBlock& rows) {
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double t = rows.t(i);
    const double* r = rows.row(i);
    for (auto& a : acc_) {
      const double x = r[a.column];
      if (!std::isnan(x)) add(a, t, x);  // NaN: the signal is not due in this row
    }
  }
}

std::vector<double> MetricsSink::values() const {
  std::vector<double> v;
  v.reserve(acc_.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const auto& a : acc_) {
    const MetricSpec& m = *a.m;
    if (m.kind == MetricKind::at) {
      v.push_back(a.value);
      continue;
    }
    if (a.n == 0) {
      v.push_back(nan);
      continue;
    }
    switch (m.kind) {
      case MetricKind::mean:
      case MetricKind::rms: {
        const double span = a.t_prev - a.t_first;
        const double avg = span > 0 ? a.integral / span : a.x_prev;
        v.push_back(m.kind == MetricKind::rms ? std::sqrt(avg) : avg);
        break;
      }
      case MetricKind::settling_time:
        v.push_back(a.outside_now ? std::numeric_limits<double>::infinity() : a.value);
        break;
      default:
        v.push_back(a.value);
    }
  }
  return v;
}

}  // namespace blocksim
