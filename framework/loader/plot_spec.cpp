#include "framework/loader/plot_spec.hpp"

#include <algorithm>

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
      diags.error(at / key, std::string(key) + " contains " + bad + " (control characters are not allowed in plot text)");
  };
  for (std::size_t i = 0; i < plots.size(); ++i) {
    const JsonPath p = path / i;
    const json& f = plots[i];
    if (!f.is_object()) {
      diags.error(p, "a plot must be an object with \"file\" and \"panels\"");
      continue;
    }
    for (auto it = f.begin(); it != f.end(); ++it)
      if (it.key() != "file" && it.key() != "title" && it.key() != "panels")
        diags.error(p / it.key(), "unknown plot key \"" + it.key() + "\" (known: file, title, panels)");
    if (!f.contains("file") || !f["file"].is_string() || f["file"].get<std::string>().find('/') != std::string::npos ||
        f["file"].get<std::string>().size() < 5 || !f["file"].get<std::string>().ends_with(".png"))
      diags.error(p / "file", "plot needs \"file\": a PNG file name without folders (\"name.png\")");
    check_text(f, "title", p);
    if (!f.contains("panels") || !f["panels"].is_array() || f["panels"].empty()) {
      diags.error(p / "panels", "plot needs a non-empty \"panels\" array");
      continue;
    }
    for (std::size_t k = 0; k < f["panels"].size(); ++k) {
      const JsonPath pp = p / "panels" / k;
      const json& pan = f["panels"][k];
      if (!pan.is_object()) {
        diags.error(pp, "a panel must be an object with \"series\"");
        continue;
      }
      for (auto it = pan.begin(); it != pan.end(); ++it)
        if (it.key() != "ylabel" && it.key() != "series" && it.key() != "skip_until" && it.key() != "yrange")
          diags.error(pp / it.key(), "unknown panel key \"" + it.key() + "\" (known: ylabel, series, skip_until, yrange)");
      check_text(pan, "ylabel", pp);
      if (pan.contains("skip_until") && !pan["skip_until"].is_number())
        diags.error(pp / "skip_until", "skip_until must be a number (seconds)");
      if (pan.contains("yrange") && !(pan["yrange"].is_array() && pan["yrange"].size() == 2 &&
                                      pan["yrange"][0].is_number() && pan["yrange"][1].is_number()))
        diags.error(pp / "yrange", "yrange must be [low, high]");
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
        for (auto it = ser.begin(); it != ser.end(); ++it)
          if (it.key() != "signal" && it.key() != "label")
            diags.error(sp / it.key(), "unknown series key \"" + it.key() + "\" (known: signal, label)");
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
      for (std::size_t s = 0; s < pan["series"].size(); ++s) {
        const json& ser = pan["series"][s];
        if (!ser.is_object() || !ser.contains("signal") || !ser["signal"].is_string()) continue;
        const std::string sig = ser["signal"].get<std::string>();
        if (std::find(columns.begin(), columns.end(), sig) != columns.end()) continue;
        const JsonPath at = path / i / "panels" / k / "series" / s / "signal";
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
