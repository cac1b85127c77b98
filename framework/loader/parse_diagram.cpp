#include "framework/loader/parse_diagram.hpp"

#include <algorithm>
#include <fstream>
#include <system_error>
#include <unordered_set>

#include "framework/core/file_digest.hpp"
#include "framework/loader/plot_spec.hpp"
#include "framework/output/run_description.hpp"
#include "framework/core/params.hpp"

namespace blocksim {

using nlohmann::json;
namespace fs = std::filesystem;

bool split_port_ref(const std::string& ref, std::string& block, std::string& port) {
  const auto dot = ref.rfind('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == ref.size()) return false;
  block = ref.substr(0, dot);
  port = ref.substr(dot + 1);
  return true;
}

namespace {

// 1-based line and column of byte `pos` in `text`.
void line_col(const std::string& text, std::size_t pos, int& line, int& col) {
  line = 1;
  col = 1;
  for (std::size_t i = 0; i < pos && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
}

// Refuses pathologically deep nesting (keeps every later recursive walk safe) and texts
// with more JSON values than kMaxJsonValues, before parsing.
bool check_depth(const std::string& text, Diagnostics& diags) {
  int depth = 0;
  bool in_string = false, escape = false;
  std::size_t values = 1;  // each further value or member follows a comma or opens a container
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escape)
        escape = false;
      else if (c == '\\')
        escape = true;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"')
      in_string = true;
    else if (c == ',' && ++values > kMaxJsonValues) {
      Diagnostic d;
      line_col(text, i, d.line, d.column);
      d.message = "more than " + std::to_string(kMaxJsonValues) + " JSON values (the file is " +
                  std::to_string(text.size() >> 20) + " MiB): too large for a diagram, refused before parsing";
      diags.add(d);
      return false;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) {
        Diagnostic d;
        line_col(text, i, d.line, d.column);
        d.message = "nesting deeper than " + std::to_string(kMaxJsonDepth) + " levels";
        diags.add(d);
        return false;
      }
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return true;
}

}  // namespace

bool read_every(const json& j, const JsonPath& path, int& out, Diagnostics& diags) {
  if (!j.is_number_integer() || j.get<long long>() < 1 || j.get<long long>() > 1'000'000'000) {
    diags.error(path, "every must be a whole number from 1 to 1e9 (log every k-th output time), got " + brief(j));
    return false;
  }
  out = static_cast<int>(j.get<long long>());
  return true;
}

void check_keys(const json& obj, const JsonPath& path, const std::vector<std::string>& known, const char* what,
                Diagnostics& diags) {
  std::string list;
  for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
  for (auto it = obj.begin(); it != obj.end(); ++it)
    if (std::find(known.begin(), known.end(), it.key()) == known.end())
      diags.error(path / it.key(), "unknown " + std::string(what) + " key \"" + it.key() + "\"" +
                                       did_you_mean(it.key(), known) + " (known: " + list + ")");
}

namespace {

// A name: 1-200 letters, digits, '_' or '-'. In a flattened diagram block names are paths
// of such names joined by '/' ("controller/law"), of at most 4000 characters.
bool is_valid_name(const std::string& s, bool path = false) {
  if (s.empty() || s.size() > (path ? 4000u : 200u)) return false;
  if (path && (s.front() == '/' || s.back() == '/' || s.find("//") != std::string::npos)) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || (path && c == '/'))) return false;
  return true;
}

const char* type_name(const json& j) { return j.type_name(); }

// The keys that make a subsystem instance sampled (sampled_subsystem.hpp).
constexpr const char* kSamplingKeys[] = {"sample_time", "method", "substeps"};

// An entry's sampling keys as an object, null when it has none (checked where the blocks
// are grouped: loader/sampled_groups.hpp).
json sampling_of(const json& entry) {
  json sampling;
  for (const char* key : kSamplingKeys)
    if (auto k = entry.find(key); k != entry.end()) sampling[key] = *k;
  return sampling;
}

}  // namespace

namespace {

// "blocks": names, types or subsystem files, params objects.
void read_blocks(const json& j, DiagramSpec& spec, Diagnostics& diags) {
  auto bit = j.find("blocks");
  if (bit == j.end()) {
    diags.error("", "missing required key \"blocks\" (an array of blocks)");
  } else if (!bit->is_array()) {
    diags.error("/blocks", std::string("blocks must be an array, got ") + type_name(*bit));
  } else {
    for (std::size_t i = 0; i < bit->size(); ++i) {
      const json& b = (*bit)[i];
      const JsonPath path = JsonPath() / "blocks" / i;
      BlockSpec bs;
      if (!b.is_object()) {
        diags.error(path, std::string("a block must be an object with name, type and params, got ") + type_name(b));
        bs.valid = false;
        spec.blocks.push_back(bs);
        continue;
      }
      check_keys(b, path, {"name", "type", "params", "description", "subsystem", "sample_time", "method", "substeps"},
                 "block", diags);
      bs.origin = path;
      auto n = b.find("name");
      if (n == b.end() || !n->is_string()) {
        diags.error((n == b.end() ? path : path / "name"),
                    n == b.end() ? "block without a \"name\""
                                 : std::string("block name must be a string, got ") + type_name(*n));
        bs.valid = false;
      } else if (!is_valid_name(n->get<std::string>(), spec.flattened)) {
        diags.error(path / "name",
                    "block name \"" + n->get<std::string>() + "\" must be 1-200 letters, digits, '_' or '-'");
        bs.valid = false;
      } else {
        bs.name = n->get<std::string>();
      }
      auto t = b.find("type");
      auto sub = b.find("subsystem");
      if (sub == b.end())
        for (const char* key : kSamplingKeys)
          if (b.contains(key))
            diags.error(path / key, std::string("\"") + key +
                                        "\" belongs to a subsystem entry (a sampled subsystem); a "
                                        "block's own sample time is one of its params");
      if (sub != b.end()) {
        if (t != b.end()) diags.error(path, "a block has a \"type\" or a \"subsystem\", not both");
        if (!sub->is_string() || sub->get<std::string>().empty())
          diags.error(path / "subsystem", "subsystem must be the path of a diagram file");
        else
          bs.subsystem = sub->get<std::string>();
        bs.type = "subsystem";
        bs.sampling = sampling_of(b);
      } else if (t == b.end() || !t->is_string()) {
        diags.error((t == b.end() ? path : path / "type"),
                    t == b.end() ? "block without a \"type\""
                                 : std::string("block type must be a string, got ") + type_name(*t));
        bs.valid = false;
      } else {
        bs.type = t->get<std::string>();
      }
      if (auto p = b.find("params"); p != b.end()) {
        if (!p->is_object()) {
          diags.error(path / "params", std::string("params must be an object, got ") + type_name(*p));
          bs.valid = false;
        } else {
          bs.params = *p;
        }
      }
      spec.blocks.push_back(bs);
    }
  }
}

// "connections": from one output to one or more inputs.
void read_connections(const json& j, DiagramSpec& spec, Diagnostics& diags) {
  if (auto cit = j.find("connections"); cit != j.end()) {
    if (!cit->is_array()) {
      diags.error("/connections", std::string("connections must be an array, got ") + type_name(*cit));
    } else {
      for (std::size_t i = 0; i < cit->size(); ++i) {
        const json& c = (*cit)[i];
        const JsonPath path = JsonPath() / "connections" / i;
        if (!c.is_object()) {
          diags.error(path, std::string("a connection must be an object {\"from\": \"block.port\", "
                                        "\"to\": \"block.port\"}, got ") +
                                type_name(c));
          continue;
        }
        check_keys(c, path, {"from", "to"}, "connection", diags);
        auto f = c.find("from");
        auto to = c.find("to");
        if (f == c.end() || !f->is_string()) {
          diags.error((f == c.end() ? path : path / "from"), "connection needs \"from\": \"block.port\" (a string)");
          continue;
        }
        std::vector<std::pair<std::string, JsonPath>> targets;
        if (to != c.end() && to->is_string()) {
          targets.push_back({to->get<std::string>(), path / "to"});
        } else if (to != c.end() && to->is_array() && !to->empty()) {
          for (std::size_t k = 0; k < to->size(); ++k) {
            if (!(*to)[k].is_string())
              diags.error(path / "to" / k, "each \"to\" entry must be a string \"block.port\"");
            else
              targets.push_back({(*to)[k].get<std::string>(), path / "to" / k});
          }
        } else {
          diags.error((to == c.end() ? path : path / "to"),
                      "connection needs \"to\": \"block.port\" or a non-empty array of them");
          continue;
        }
        for (auto& [target, tpath] : targets)
          spec.connections.push_back({f->get<std::string>(), target, Origin(path / "from"), Origin(tpath)});
      }
    }
  }
}

// "log": the signals logged, with their decimation.
void read_log(const json& j, DiagramSpec& spec, Diagnostics& diags) {
  if (auto lit = j.find("log"); lit != j.end()) {
    if (!lit->is_array()) {
      diags.error("/log", std::string("log must be an array of \"block.port\" strings, got ") + type_name(*lit));
    } else {
      for (std::size_t i = 0; i < lit->size(); ++i) {
        const JsonPath path = JsonPath() / "log" / i;
        const json& e = (*lit)[i];
        if (e.is_string()) {
          spec.log.push_back({e.get<std::string>(), Origin(path), 0});
        } else if (e.is_object()) {
          check_keys(e, path, {"signal", "every"}, "log entry", diags);
          LogSpec l{"", Origin(path), 0};
          if (auto sit = e.find("signal"); sit == e.end() || !sit->is_string())
            diags.error(path / "signal", "a log entry needs \"signal\": \"block.port\"");
          else
            l.signal = sit->get<std::string>();
          if (auto eit = e.find("every"); eit != e.end()) read_every(*eit, path / "every", l.every, diags);
          if (!l.signal.empty()) spec.log.push_back(l);
        } else {
          diags.error(path,
                      "log entries must be strings \"block.port\" or objects {\"signal\": \"block.port\", "
                      "\"every\": k}");
        }
      }
    }
  }
}

// "output": result formats, decimation, compression.
void read_output(const json& j, DiagramSpec& spec, Diagnostics& diags) {
  if (auto oit = j.find("output"); oit != j.end()) {
    if (!oit->is_object()) {
      diags.error("/output",
                  std::string("output must be an object {\"format\": [...], \"every\": k}, got ") + type_name(*oit));
    } else {
      check_keys(*oit, JsonPath() / "output", {"format", "every", "compression"}, "output", diags);
      if (auto cit = oit->find("compression"); cit != oit->end()) {
        if (!cit->is_string() || parse_compression(cit->get<std::string>()) < 0)
          diags.error("/output/compression",
                      "compression must be \"none\", \"gzip\" or \"gzip:N\" (N = 1..9), got " + brief(*cit));
        else
          spec.compression = cit->get<std::string>();
      }
      if (auto fit = oit->find("format"); fit != oit->end()) {
        const json list = fit->is_string() ? json::array({*fit}) : *fit;
        if (!list.is_array() || list.empty()) {
          diags.error("/output/format", "format must be \"csv\", \"hdf5\", \"mat\" or a list of them");
        } else {
          for (std::size_t i = 0; i < list.size(); ++i) {
            const JsonPath path =
                fit->is_string() ? JsonPath() / "output" / "format" : JsonPath() / "output" / "format" / i;
            const std::string f = list[i].is_string() ? list[i].get<std::string>() : "";
            if (results_file_name(f).empty())
              diags.error(path, "unknown format " + brief(list[i]) + " (known: csv, hdf5, mat)");
            else if (std::find(spec.formats.begin(), spec.formats.end(), f) == spec.formats.end())
              spec.formats.push_back(f);
          }
        }
      }
      if (auto eit = oit->find("every"); eit != oit->end())
        read_every(*eit, JsonPath() / "output" / "every", spec.log_every, diags);
    }
  }
}

// "interface": what a subsystem file exposes.
void read_interface(const json& j, DiagramSpec& spec, Diagnostics& diags) {
  if (auto iit = j.find("interface"); iit != j.end()) {
    spec.has_interface = true;
    if (!iit->is_object()) {
      diags.error("/interface", "interface must be an object with inputs, outputs, params");
    } else {
      check_keys(*iit, JsonPath() / "interface", {"inputs", "outputs", "params"}, "interface", diags);
      auto read_map = [&](const char* key, std::map<std::string, DiagramSpec::Exposed>& out, bool many) {
        auto it = iit->find(key);
        if (it == iit->end()) return;
        const JsonPath p = JsonPath() / "interface" / key;
        if (!it->is_object()) {
          diags.error(p, std::string(key) + " must be an object {\"name\": \"block.port\"}");
          return;
        }
        for (auto e = it->begin(); e != it->end(); ++e) {
          const JsonPath ep = p / e.key();
          if (!is_valid_name(e.key()))
            diags.error(ep, "exposed name \"" + e.key() + "\" must be letters, digits, '_' or '-'");
          DiagramSpec::Exposed x;
          x.path = ep;
          const json* targets = &*e;
          const bool input = std::string(key) == "inputs";
          if (input && e->is_object()) {  // {"to": targets, "default": "block.port"}
            check_keys(*e, ep, {"to", "default"}, "exposed input", diags);
            auto to = e->find("to");
            if (to == e->end()) {
              diags.error(ep,
                          "an exposed input written as an object needs \"to\" (the inner \"block.port\"s it feeds)");
              continue;
            }
            targets = &*to;
            if (auto d = e->find("default"); d != e->end()) {
              if (!d->is_string() || d->get<std::string>().empty()) {
                diags.error(ep / "default",
                            "default must be the inner output (\"block.port\") that feeds the input "
                            "when the instance leaves it unconnected, got " +
                                brief(*d));
                continue;
              }
              x.default_source = d->get<std::string>();
            }
          }
          if (targets->is_string()) {
            x.targets.push_back(targets->get<std::string>());
          } else if (many && targets->is_array() && !targets->empty()) {
            for (const auto& t : *targets) {
              if (t.is_string())
                x.targets.push_back(t.get<std::string>());
              else
                diags.error(ep, "targets must be \"block.port\" strings");
            }
          } else {
            diags.error(
                ep,
                many
                    ? (input ? "must be \"block.port\", an array of them, or {\"to\": ..., \"default\": \"block.port\"}"
                             : "must be \"block.port\" or an array of them")
                    : "must be a \"block.port\" string");
            continue;
          }
          out[e.key()] = x;
        }
      };
      read_map("inputs", spec.interface_inputs, true);
      read_map("outputs", spec.interface_outputs, false);
      read_map("params", spec.interface_params, true);
    }
  }
}

// "plugins": shared libraries with block types.
void read_plugins(const json& j, DiagramSpec& spec, Diagnostics& diags) {
  if (auto pit = j.find("plugins"); pit != j.end()) {
    if (!pit->is_array()) {
      diags.error("/plugins", std::string("plugins must be an array of shared-library paths, got ") + type_name(*pit));
    } else {
      for (std::size_t i = 0; i < pit->size(); ++i) {
        if (!(*pit)[i].is_string() || (*pit)[i].get<std::string>().empty())
          diags.error("/plugins/" + std::to_string(i), "each plugin must be a non-empty path string");
        else
          spec.plugins.push_back({(*pit)[i].get<std::string>(), Origin(JsonPath() / "plugins" / i)});
      }
    }
  }
}

// "subsystems" of a flattened diagram (flattened_diagram.hpp): the instances its blocks came
// from, with their exposed ports and sampling, as flatten_subsystems remembers them.
void read_flat_subsystems(const json& j, DiagramSpec& spec, Diagnostics& diags) {
  auto sit = j.find("subsystems");
  if (sit == j.end()) return;
  const JsonPath top = JsonPath() / "subsystems";
  if (!spec.flattened) {
    diags.error(top,
                "\"subsystems\" belongs to a flattened diagram (diagram.flat.json, with \"flattened\"); a "
                "diagram uses a subsystem as a block entry with \"subsystem\": FILE");
    return;
  }
  if (!sit->is_array()) {
    diags.error(top, std::string("subsystems must be an array of subsystem instances, got ") + type_name(*sit));
    return;
  }
  auto is_ref = [](const json& r) { return r.is_string() && r.get<std::string>().find('.') != std::string::npos; };
  for (std::size_t i = 0; i < sit->size(); ++i) {
    const json& e = (*sit)[i];
    const JsonPath path = top / i;
    if (!e.is_object()) {
      diags.error(path, std::string("a subsystem instance must be an object with name, inputs and outputs, got ") +
                            type_name(e));
      continue;
    }
    check_keys(e, path, {"name", "file", "inputs", "outputs", "sample_time", "method", "substeps"},
               "subsystem instance", diags);
    SubsystemInstance inst;
    inst.origin = Origin(path);
    bool ok = true;
    auto n = e.find("name");
    if (n == e.end() || !n->is_string() || !is_valid_name(n->get<std::string>(), true)) {
      diags.error(n == e.end() ? path : path / "name",
                  "a subsystem instance needs a \"name\": names joined by '/' (\"controller\", \"controller/law\")");
      ok = false;
    } else {
      inst.name = n->get<std::string>();
    }
    if (auto f = e.find("file"); f != e.end()) {
      if (f->is_string())
        inst.file = f->get<std::string>();
      else
        diags.error(path / "file", std::string("file must be a string, got ") + type_name(*f)), ok = false;
    }
    if (auto in = e.find("inputs"); in != e.end()) {
      if (!in->is_object()) {
        diags.error(path / "inputs", "inputs must map each exposed input to the inner \"block.port\"s it feeds");
        ok = false;
      } else {
        for (const auto& [name, targets] : in->items()) {
          if (!targets.is_array() || targets.empty() || !std::all_of(targets.begin(), targets.end(), is_ref)) {
            diags.error(path / "inputs" / name,
                        "an exposed input maps to an array of inner \"block.port\"s, got " + brief(targets));
            ok = false;
            continue;
          }
          for (const auto& t : targets) inst.inputs[name].push_back(t.get<std::string>());
        }
      }
    }
    if (auto out = e.find("outputs"); out != e.end()) {
      if (!out->is_object()) {
        diags.error(path / "outputs", "outputs must map each exposed output to the inner \"block.port\" it is");
        ok = false;
      } else {
        for (const auto& [name, target] : out->items()) {
          if (!is_ref(target)) {
            diags.error(path / "outputs" / name,
                        "an exposed output maps to an inner \"block.port\", got " + brief(target));
            ok = false;
            continue;
          }
          inst.outputs[name] = target.get<std::string>();
        }
      }
    }
    inst.sampling = sampling_of(e);
    if (ok) spec.instances.push_back(std::move(inst));
  }
}

}  // namespace

DiagramSpec parse_diagram(const std::string& text, const std::string& file, Diagnostics& diags) {
  DiagramSpec spec;
  spec.file = file;
  spec.text = text;
  json j;
  if (!parse_json_text(text, j, diags)) return spec;
  if (!j.is_object()) {
    diags.error("", std::string("a diagram must be a JSON object, got ") + type_name(j));
    return spec;
  }
  check_keys(j, JsonPath(),
             {"blocksim", "name", "description", "blocks", "connections", "simulation", "log", "output", "plots",
              "plugins", "interface", "flattened", "subsystems", "reference"},
             "top-level", diags);
  if (auto it = j.find("flattened"); it != j.end()) {
    // Written by blocksim into results folders: the files the diagram was flattened from.
    if (!it->is_array())
      diags.error("/flattened", "flattened must be the array of files the diagram was made from, got " + brief(*it));
    spec.flattened = true;
  }
  if (auto it = j.find("blocksim"); it != j.end()) {
    if (!it->is_number_integer() || it->get<int>() != kDiagramFormatVersion)
      diags.error("/blocksim", "unsupported diagram format version " + brief(*it) + " (this blocksim reads version " +
                                   std::to_string(kDiagramFormatVersion) + ")");
  }
  auto read_string = [&](const char* key, std::string& out, bool required) {
    auto it = j.find(key);
    if (it == j.end()) {
      if (required) diags.error("", std::string("missing required key \"") + key + "\"");
      return;
    }
    if (!it->is_string())
      diags.error(std::string("/") + key, std::string(key) + " must be a string, got " + type_name(*it));
    else
      out = it->get<std::string>();
  };
  read_string("name", spec.name, true);
  if (const std::string bad = describe_control_character(spec.name); !bad.empty())
    diags.error("/name", "name contains " + bad + " (control characters are not allowed)");
  read_string("description", spec.description, false);

  read_blocks(j, spec, diags);
  read_connections(j, spec, diags);
  if (auto sit = j.find("simulation"); sit != j.end()) {
    spec.simulation = read_simulation_settings(*sit, "/simulation", diags);
    spec.simulation_source = *sit;
  }

  if (auto rit = j.find("reference"); rit != j.end())
    spec.reference = read_reference_solution(*rit, "/reference", diags);
  read_log(j, spec, diags);
  read_output(j, spec, diags);
  read_interface(j, spec, diags);
  read_plugins(j, spec, diags);
  read_flat_subsystems(j, spec, diags);
  if (auto pit = j.find("plots"); pit != j.end()) {
    check_plot_structure(*pit, JsonPath() / "plots", diags);
    if (pit->is_array()) spec.plots = *pit;
  }
  return spec;
}

namespace {

// Duplicate keys: JSON leaves their meaning open (nlohmann keeps the last, others the
// first), so a diagram with one is ambiguous. A SAX handler that keeps only where it is:
// the key or index of every enclosing value, and each object's keys so far.
class DuplicateKeys final : public nlohmann::json_sax<json> {
 public:
  explicit DuplicateKeys(Diagnostics& diags) : diags_(diags) {}
  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override { return open(false); }
  bool start_array(std::size_t) override { return open(true); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }
  bool key(string_t& k) override {
    Frame& f = frames_.back();
    f.key = k;
    if (!f.keys.insert(k).second)
      diags_.error(pointer(frames_.size()),
                   "duplicate key \"" + safe_snippet(k, 60) + "\" in " +
                       (frames_.size() > 1 ? pointer(frames_.size() - 1).str() : std::string("the top-level object")) +
                       " (given twice; say it once)");
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override {
    return false;  // the DOM parse has reported it
  }

 private:
  struct Frame {
    bool array = false;
    long index = -1;                       // arrays: index of the current element
    std::string key;                       // objects: the current key
    std::unordered_set<std::string> keys;  // objects: the keys so far (an object may have 1e5)
  };
  bool value() {
    if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
    return true;
  }
  bool open(bool array) {
    value();
    frames_.push_back({array, -1, {}, {}});
    return true;
  }
  bool close() {
    frames_.pop_back();
    return true;
  }
  JsonPath pointer(std::size_t depth) const {
    JsonPath p;
    for (std::size_t i = 0; i < depth && i < frames_.size(); ++i)
      p = frames_[i].array ? p / static_cast<std::size_t>(frames_[i].index) : p / frames_[i].key;
    return p;
  }
  Diagnostics& diags_;
  std::vector<Frame> frames_;
};

}  // namespace

// The text as JSON (parse_diagram.hpp): size, depth and value-count limits, duplicate keys, syntax, NUL bytes.
// false (with the problems in diags) when it is not a JSON document blocksim may read.
bool parse_json_text(const std::string& text, json& j, Diagnostics& diags) {
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    diags.error("", "the file is empty (expected a JSON object describing a diagram)");
    return false;
  }
  if (text.size() > kMaxDiagramBytes) {
    diags.error("", "the file is " + std::to_string(text.size() >> 20) + " MiB: larger than a diagram can be (" +
                        std::to_string(kMaxDiagramBytes >> 20) + " MiB)");
    return false;
  }
  if (!check_depth(text, diags)) return false;
  try {
    j = json::parse(text);
    // Duplicate keys, with their paths: a second pass, of events only (nlohmann's parse
    // callback scans an array's elements at the end of each object in it: quadratic).
    DuplicateKeys dup(diags);
    json::sax_parse(text, &dup);
    if (!diags.empty()) return false;
  } catch (const std::bad_alloc&) {
    diags.error("", "out of memory while parsing the file (" + std::to_string(text.size() >> 20) + " MiB)");
    return false;
  } catch (const json::parse_error& e) {
    Diagnostic d;
    line_col(text, e.byte > 0 ? e.byte - 1 : 0, d.line, d.column);
    std::string msg = e.what();
    // nlohmann's text starts with "[json.exception.parse_error.101] parse error at line..":
    // keep its description, we print the position ourselves.
    if (auto p = msg.find(": "); p != std::string::npos) msg = msg.substr(p + 2);
    // It quotes what it last read, which may be a long run of a file that is not JSON at
    // all: show a short, escaped piece of it.
    if (auto lr = msg.find("last read: '"); lr != std::string::npos) {
      const auto start = lr + 12, end = msg.rfind('\'');
      const std::string read =
          end != std::string::npos && end > start ? msg.substr(start, end - start) : msg.substr(start);
      msg = msg.substr(0, start) + safe_snippet(read, 24) + "'";
    }
    d.message = "not valid JSON: " + safe_snippet(msg, 200);
    diags.add(d);
    return false;
  } catch (const json::exception& e) {
    // e.g. "number overflow parsing '1e999'": point at the literal when it can be found.
    Diagnostic d;
    std::string msg = e.what();
    if (auto p = msg.find("] "); p != std::string::npos) msg = msg.substr(p + 2);
    const auto q1 = msg.find('\''), q2 = msg.rfind('\'');
    if (q1 != std::string::npos && q2 > q1) {
      const auto at = text.find(msg.substr(q1 + 1, q2 - q1 - 1));
      if (at != std::string::npos) line_col(text, at, d.line, d.column);
    }
    d.message = "not valid JSON: " + msg;
    diags.add(d);
    return false;
  }
  if (const auto nul = text.find('\0'); nul != std::string::npos) {
    // The parser stops at a NUL byte: what follows it would be silently ignored.
    Diagnostic d;
    line_col(text, nul, d.line, d.column);
    d.message = "the file contains a NUL byte (a diagram is JSON text; is this a binary file, or two files joined?)";
    diags.add(d);
    return false;
  }
  return true;
}

namespace {
// Whether `f` (absolute) is inside the folder `dir`, symbolic links followed.
bool inside(const fs::path& f, const fs::path& dir) {
  std::error_code ec;
  const fs::path rel = fs::weakly_canonical(f, ec).lexically_relative(fs::weakly_canonical(dir, ec));
  return !ec && !rel.empty() && *rel.begin() != "..";
}

void resolve_model_files(json& j, const fs::path& dir, std::vector<SourceFile>& sources, const JsonPath& at,
                         Diagnostics& diags) {
  if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) resolve_model_files(j[i], dir, sources, at / i, diags);
    return;
  }
  if (!j.is_object()) return;
  const auto type = j.find("type");
  const auto file = j.find("file");
  const bool data = type != j.end() && (*type == "csv" || *type == "hdf5");
  if (type != j.end() && (*type == "urdf" || data) && file != j.end() && file->is_string()) {
    fs::path f(file->get<std::string>());
    if (f.is_relative() && !f.empty()) f = (dir / f).lexically_normal();
    *file = f.string();
    // A data file (a table, a measured signal) is read from the diagram's folder only: a
    // diagram from elsewhere cannot make blocksim read, and record in its results, files
    // outside it.
    if (data && !f.empty() && !inside(f, dir)) {
      diags.add(
          {(at / "file").str(),
           "data file " + f.string() + " is outside the diagram's folder " + dir.string() +
               " (a diagram reads its data files from its own folder or below, links followed; copy the file there)"});
      *file = "";
      return;
    }
    std::error_code ec;
    const auto size = fs::is_regular_file(f, ec) ? fs::file_size(f, ec) : 0;
    // Regular files the model will read (the model itself refuses the rest, and the large).
    const bool listed =
        std::any_of(sources.begin(), sources.end(), [&](const SourceFile& s) { return s.path == f.string(); });
    if (!ec && !listed && size > 0 && (data || size <= kMaxDiagramBytes))
      sources.push_back({data ? "data" : "urdf", f.string(), sha256_file_hex(f.string()), size});
    return;
  }
  for (auto& [k, v] : j.items()) resolve_model_files(v, dir, sources, at / k, diags);
}
}  // namespace

void resolve_model_files(DiagramSpec& spec, Diagnostics& diags) {
  for (auto& b : spec.blocks) {
    const std::size_t before = diags.items().size();
    resolve_model_files(b.params, spec.dir, spec.sources, b.origin.path / "params", diags);
    if (diags.items().size() != before) b.valid = false;  // reported: not made (nor reported again)
  }
}

DiagramSpec read_diagram_file(const std::string& path, Diagnostics& diags) {
  std::error_code ec;
  const fs::path p(path);
  std::string text;
  if (!read_text_file(path, text, diags, "diagram")) return {};
  DiagramSpec spec = parse_diagram(text, path, diags);
  spec.dir = fs::absolute(p, ec).lexically_normal().parent_path();
  spec.sources.push_back(
      {"diagram", fs::weakly_canonical(fs::absolute(p, ec), ec).string(), sha256_hex(text), text.size()});
  resolve_model_files(spec, diags);
  return spec;
}

DiagramSpec DiagramFileCache::read(const std::string& path, Diagnostics& diags) {
  std::lock_guard<std::mutex> g(mu_);
  auto it = files_.find(path);
  if (it == files_.end()) {
    Diagnostics d;
    DiagramSpec spec = read_diagram_file(path, d);
    it = files_.emplace(path, std::make_pair(std::move(spec), std::move(d))).first;
  }
  for (const auto& item : it->second.second.items()) diags.add(item);
  return it->second.first;
}

DiagramSpec read_diagram_file(const std::string& path, Diagnostics& diags, DiagramFileCache* cache) {
  return cache ? cache->read(path, diags) : read_diagram_file(path, diags);
}

}  // namespace blocksim
