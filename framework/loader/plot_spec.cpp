#include "framework/loader/plot_spec.hpp"

#include <algorithm>
#include <map>

#include "framework/core/params.hpp"
#include "framework/loader/parse_diagram.hpp"

namespace blocksim {

using nlohmann::json;

void check_plot_structure(const json& plots, const JsonPath& path, Diagnostics& diags) {
  if (!plots.is_array()) {
    diags.error(path, std::string("plots must be an array, got ") + plots.type_name());
    return;
  }
  // Text that reaches the gnuplot script: strings without control characters.
  auto check_text = [&](const json& obj, const char* key, const JsonPath& at) {
    if (!obj.contains(key)) return;
    if (!obj[key].is_string()) {
      diags.error(at / key, std::string(key) + " must be a string");
      return;
    }
    if (const std::string bad = describe_control_character(obj[key].get<std::string>()); !bad.empty())
      diags.error(at / key,
                  std::string(key) + " contains " + bad + " (control characters are not allowed in plot text)");
  };
  // What gnuplot would refuse only after a whole run, or draw unreadably, is refused here:
  // two figures to one file, more panels than a figure can show.
  constexpr std::size_t kMaxPanels = 24;
  std::map<std::string, std::size_t> file_of;  // figure file -> the plot that writes it
  for (std::size_t i = 0; i < plots.size(); ++i) {
    const JsonPath p = path / i;
    const json& f = plots[i];
    if (!f.is_object()) {
      diags.error(p, "a plot must be an object with \"file\" and \"panels\"");
      continue;
    }
    check_keys(f, p, {"file", "title", "panels"}, "plot", diags);
    auto figure_file = [](const json& v) {
      if (!v.is_string()) return false;
      const std::string n = v.get<std::string>();
      if (n.size() < 5 || n.find('/') != std::string::npos || n.find('\\') != std::string::npos || n.front() == '.')
        return false;
      return n.ends_with(".png") || n.ends_with(".svg") || n.ends_with(".pdf");
    };
    if (!f.contains("file") || !figure_file(f["file"])) {
      diags.error(p / "file",
                  "plot needs \"file\": a file name without folders ending in .png, .svg or .pdf (\"name.png\")");
    } else if (const auto [it, fresh] = file_of.emplace(f["file"].get<std::string>(), i); !fresh) {
      diags.error(p / "file", "plot " + std::to_string(it->second) + " writes \"" + it->first +
                                  "\" already: each plot needs a file of its own");
    }
    check_text(f, "title", p);
    if (!f.contains("panels") || !f["panels"].is_array() || f["panels"].empty()) {
      diags.error(p / "panels", "plot needs a non-empty \"panels\" array");
      continue;
    }
    if (f["panels"].size() > kMaxPanels)
      diags.error(p / "panels", "a plot has at most " + std::to_string(kMaxPanels) + " panels (" +
                                    std::to_string(f["panels"].size()) + " here): split them over several plots");
    for (std::size_t k = 0; k < f["panels"].size(); ++k) {
      const JsonPath pp = p / "panels" / k;
      const json& pan = f["panels"][k];
      if (!pan.is_object()) {
        diags.error(pp, "a panel must be an object with \"series\"");
        continue;
      }
      check_keys(pan, pp, {"ylabel", "series", "skip_until", "yrange", "log_y", "x", "xlabel"}, "panel", diags);
      if (pan.contains("x") && !pan["x"].is_string())
        diags.error(pp / "x",
                    "x must be a logged column (\"plant.y[0]\"): the panel then draws each series against it");
      check_text(pan, "xlabel", pp);
      if (pan.contains("log_y") && !pan["log_y"].is_boolean())
        diags.error(pp / "log_y", "log_y must be true or false (true: |y| on a logarithmic axis)");
      check_text(pan, "ylabel", pp);
      if (pan.contains("skip_until") && !pan["skip_until"].is_number())
        diags.error(pp / "skip_until", "skip_until must be a number (seconds)");
      if (pan.contains("yrange") && !(pan["yrange"].is_array() && pan["yrange"].size() == 2 &&
                                      pan["yrange"][0].is_number() && pan["yrange"][1].is_number()))
        diags.error(pp / "yrange", "yrange must be [low, high]");
      else if (pan.contains("yrange")) {
        const double lo = pan["yrange"][0].get<double>(), hi = pan["yrange"][1].get<double>();
        if (!(lo < hi))
          diags.error(pp / "yrange", "yrange [" + fmt_number(lo) + ", " + fmt_number(hi) + "] must have low < high");
        else if (pan.contains("log_y") && pan["log_y"].is_boolean() && pan["log_y"].get<bool>() && !(lo > 0))
          diags.error(pp / "yrange", "a log_y panel's yrange must be positive, got [" + fmt_number(lo) + ", " +
                                         fmt_number(hi) + "] (the axis shows |y|)");
      }
      if (!pan.contains("series") || !pan["series"].is_array() || pan["series"].empty()) {
        diags.error(pp / "series", "panel needs a non-empty \"series\" array");
        continue;
      }
      for (std::size_t s = 0; s < pan["series"].size(); ++s) {
        const JsonPath sp = pp / "series" / s;
        const json& ser = pan["series"][s];
        if (!ser.is_object() || !ser.contains("signal") || !ser["signal"].is_string()) {
          diags.error(sp, "a series must be {\"signal\": \"block.port[i]\", \"label\": \"...\"}");
          continue;
        }
        check_keys(ser, sp, {"signal", "label", "dashed"}, "series", diags);
        if (ser.contains("dashed") && !ser["dashed"].is_boolean())
          diags.error(sp / "dashed", "dashed must be true or false");
        check_text(ser, "label", sp);
      }
    }
  }
}

void check_plot_signals(const json& plots, const std::vector<std::string>& columns, const JsonPath& path,
                        Diagnostics& diags) {
  if (!plots.is_array()) return;
  for (std::size_t i = 0; i < plots.size(); ++i) {
    const json& f = plots[i];
    if (!f.is_object() || !f.contains("panels") || !f["panels"].is_array()) continue;
    for (std::size_t k = 0; k < f["panels"].size(); ++k) {
      const json& pan = f["panels"][k];
      if (!pan.is_object() || !pan.contains("series") || !pan["series"].is_array()) continue;
      // The series' signals, and the panel's x (an XY panel), each at its path.
      std::vector<std::pair<std::string, JsonPath>> named;
      if (pan.contains("x") && pan["x"].is_string())
        named.emplace_back(pan["x"].get<std::string>(), path / i / "panels" / k / "x");
      for (std::size_t s = 0; s < pan["series"].size(); ++s) {
        const json& ser = pan["series"][s];
        if (!ser.is_object() || !ser.contains("signal") || !ser["signal"].is_string()) continue;
        named.emplace_back(ser["signal"].get<std::string>(), path / i / "panels" / k / "series" / s / "signal");
      }
      for (const auto& [sig, at] : named) {
        if (std::find(columns.begin(), columns.end(), sig) != columns.end()) continue;
        // "port[i]" of a logged port with fewer elements: say so, not "not logged".
        const auto bracket = sig.rfind('[');
        const std::string port = bracket == std::string::npos ? sig : sig.substr(0, bracket);
        std::size_t elements = 0;
        for (const auto& c : columns)
          if (c.size() > port.size() + 2 && c.compare(0, port.size(), port) == 0 && c[port.size()] == '[') ++elements;
        if (elements > 0)
          diags.error(at, "signal \"" + sig + "\": " + port + " is logged but has " + std::to_string(elements) +
                              " element(s), " + port + "[0] to " + port + "[" + std::to_string(elements - 1) + "]");
        else
          diags.error(at, "signal \"" + sig + "\" is not a logged column (add its port to \"log\")");
      }
    }
  }
}

}  // namespace blocksim
