#include "framework/diagram_loader.hpp"
#include "framework/output/run_description.hpp"

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <system_error>

#include "framework/file_digest.hpp"
#include "framework/params.hpp"
#include "framework/plugin.hpp"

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
      if (escape) escape = false;
      else if (c == '\\') escape = true;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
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

bool read_every(const json& j, const std::string& path, int& out, Diagnostics& diags) {
  if (!j.is_number_integer() || j.get<long long>() < 1 || j.get<long long>() > 1'000'000'000) {
    diags.error(path, "every must be a whole number from 1 to 1e9 (log every k-th output time), got " + brief(j));
    return false;
  }
  out = static_cast<int>(j.get<long long>());
  return true;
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

void check_keys(const json& obj, const std::string& path, std::initializer_list<const char*> known,
                const char* what, Diagnostics& diags) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool ok = false;
    std::string list;
    for (const char* k : known) {
      ok = ok || it.key() == k;
      list += (list.empty() ? "" : ", ") + std::string(k);
    }
    if (!ok)
      diags.error(path + "/" + it.key(),
                  "unknown " + std::string(what) + " key \"" + it.key() + "\" (known: " + list + ")");
  }
}

}  // namespace

DiagramSpec parse_diagram(const std::string& text, const std::string& file, Diagnostics& diags) {
  DiagramSpec spec;
  spec.file = file;
  spec.text = text;
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    diags.error("", "the file is empty (expected a JSON object describing a diagram)");
    return spec;
  }
  if (text.size() > kMaxDiagramBytes) {
    diags.error("", "the file is " + std::to_string(text.size() >> 20) + " MiB: larger than a diagram can be (" +
                        std::to_string(kMaxDiagramBytes >> 20) + " MiB)");
    return spec;
  }
  if (!check_depth(text, diags)) return spec;
  json j;
  try {
    // Duplicate keys: JSON leaves their meaning open (nlohmann keeps the last, others the
    // first), so a diagram with one is ambiguous. Found while parsing, with their paths.
    struct Frame {
      bool array = false;
      long index = -1;  // arrays: index of the current element
      std::string key;  // objects: the current key
      std::vector<std::string> keys;
    };
    std::vector<Frame> frames;
    auto pointer = [&](std::size_t depth) {
      std::string p;
      for (std::size_t i = 0; i < depth && i < frames.size(); ++i)
        p += "/" + (frames[i].array ? std::to_string(frames[i].index) : frames[i].key);
      return p;
    };
    auto enter_element = [&] {
      if (!frames.empty() && frames.back().array) ++frames.back().index;
    };
    j = json::parse(text, [&](int, json::parse_event_t event, json& parsed) {
      switch (event) {
        case json::parse_event_t::object_start:
        case json::parse_event_t::array_start:
          enter_element();
          frames.push_back({event == json::parse_event_t::array_start, -1, {}, {}});
          break;
        case json::parse_event_t::object_end:
        case json::parse_event_t::array_end:
          if (!frames.empty()) frames.pop_back();
          break;
        case json::parse_event_t::key: {
          Frame& f = frames.back();
          f.key = parsed.get<std::string>();
          if (std::find(f.keys.begin(), f.keys.end(), f.key) != f.keys.end())
            diags.error(pointer(frames.size()), "duplicate key \"" + safe_snippet(f.key, 60) + "\" in " +
                                                    (frames.size() > 1 ? pointer(frames.size() - 1) : std::string("the top-level object")) +
                                                    " (given twice; say it once)");
          else
            f.keys.push_back(f.key);
          break;
        }
        case json::parse_event_t::value:
          enter_element();
          break;
      }
      return true;
    });
    if (!diags.empty()) return spec;
  } catch (const std::bad_alloc&) {
    diags.error("", "out of memory while parsing the file (" + std::to_string(text.size() >> 20) + " MiB)");
    return spec;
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
      const std::string read = end != std::string::npos && end > start ? msg.substr(start, end - start) : msg.substr(start);
      msg = msg.substr(0, start) + safe_snippet(read, 24) + "'";
    }
    d.message = "not valid JSON: " + safe_snippet(msg, 200);
    diags.add(d);
    return spec;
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
    return spec;
  }
  if (const auto nul = text.find('\0'); nul != std::string::npos) {
    // The parser stops at a NUL byte: what follows it would be silently ignored.
    Diagnostic d;
    line_col(text, nul, d.line, d.column);
    d.message = "the file contains a NUL byte (a diagram is JSON text; is this a binary file, or two files joined?)";
    diags.add(d);
    return spec;
  }
  if (!j.is_object()) {
    diags.error("", std::string("a diagram must be a JSON object, got ") + type_name(j));
    return spec;
  }
  check_keys(j, "", {"blocksim", "name", "description", "blocks", "connections", "simulation",
                     "log", "output", "plots", "plugins", "interface", "flattened"},
             "top-level", diags);
  if (auto it = j.find("flattened"); it != j.end()) {
    // Written by blocksim into results folders: the files the diagram was flattened from.
    if (!it->is_array())
      diags.error("/flattened", "flattened must be the array of files the diagram was made from, got " + brief(*it));
    spec.flattened = true;
  }
  if (auto it = j.find("blocksim"); it != j.end()) {
    if (!it->is_number_integer() || it->get<int>() != kDiagramFormatVersion)
      diags.error("/blocksim", "unsupported diagram format version " + brief(*it) +
                                   " (this blocksim reads version " +
                                   std::to_string(kDiagramFormatVersion) + ")");
  }
  auto read_string = [&](const char* key, std::string& out, bool required) {
    auto it = j.find(key);
    if (it == j.end()) {
      if (required) diags.error("", std::string("missing required key \"") + key + "\"");
      return;
    }
    if (!it->is_string())
      diags.error(std::string("/") + key,
                  std::string(key) + " must be a string, got " + type_name(*it));
    else
      out = it->get<std::string>();
  };
  read_string("name", spec.name, true);
  if (const std::string bad = describe_control_character(spec.name); !bad.empty())
    diags.error("/name", "name contains " + bad + " (control characters are not allowed)");
  read_string("description", spec.description, false);

  // Blocks.
  auto bit = j.find("blocks");
  if (bit == j.end()) {
    diags.error("", "missing required key \"blocks\" (an array of blocks)");
  } else if (!bit->is_array()) {
    diags.error("/blocks", std::string("blocks must be an array, got ") + type_name(*bit));
  } else {
    for (std::size_t i = 0; i < bit->size(); ++i) {
      const json& b = (*bit)[i];
      const std::string path = "/blocks/" + std::to_string(i);
      BlockSpec bs;
      if (!b.is_object()) {
        diags.error(path, std::string("a block must be an object with name, type and params, got ") +
                              type_name(b));
        bs.valid = false;
        spec.blocks.push_back(bs);
        continue;
      }
      check_keys(b, path, {"name", "type", "params", "description", "subsystem"}, "block", diags);
      bs.where = path;
      auto n = b.find("name");
      if (n == b.end() || !n->is_string()) {
        diags.error(path + (n == b.end() ? "" : "/name"),
                    n == b.end() ? "block without a \"name\""
                                 : std::string("block name must be a string, got ") + type_name(*n));
        bs.valid = false;
      } else if (!is_valid_name(n->get<std::string>(), spec.flattened)) {
        diags.error(path + "/name", "block name \"" + n->get<std::string>() +
                                        "\" must be 1-200 letters, digits, '_' or '-'");
        bs.valid = false;
      } else {
        bs.name = n->get<std::string>();
      }
      auto t = b.find("type");
      auto sub = b.find("subsystem");
      if (sub != b.end()) {
        if (t != b.end()) diags.error(path, "a block has a \"type\" or a \"subsystem\", not both");
        if (!sub->is_string() || sub->get<std::string>().empty())
          diags.error(path + "/subsystem", "subsystem must be the path of a diagram file");
        else
          bs.subsystem = sub->get<std::string>();
        bs.type = "subsystem";
      } else if (t == b.end() || !t->is_string()) {
        diags.error(path + (t == b.end() ? "" : "/type"),
                    t == b.end() ? "block without a \"type\""
                                 : std::string("block type must be a string, got ") + type_name(*t));
        bs.valid = false;
      } else {
        bs.type = t->get<std::string>();
      }
      if (auto p = b.find("params"); p != b.end()) {
        if (!p->is_object()) {
          diags.error(path + "/params",
                      std::string("params must be an object, got ") + type_name(*p));
          bs.valid = false;
        } else {
          bs.params = *p;
        }
      }
      spec.blocks.push_back(bs);
    }
  }

  // Connections.
  if (auto cit = j.find("connections"); cit != j.end()) {
    if (!cit->is_array()) {
      diags.error("/connections", std::string("connections must be an array, got ") + type_name(*cit));
    } else {
      for (std::size_t i = 0; i < cit->size(); ++i) {
        const json& c = (*cit)[i];
        const std::string path = "/connections/" + std::to_string(i);
        if (!c.is_object()) {
          diags.error(path, std::string("a connection must be an object {\"from\": \"block.port\", "
                                        "\"to\": \"block.port\"}, got ") + type_name(c));
          continue;
        }
        check_keys(c, path, {"from", "to"}, "connection", diags);
        auto f = c.find("from");
        auto to = c.find("to");
        if (f == c.end() || !f->is_string()) {
          diags.error(path + (f == c.end() ? "" : "/from"),
                      "connection needs \"from\": \"block.port\" (a string)");
          continue;
        }
        std::vector<std::pair<std::string, std::string>> targets;
        if (to != c.end() && to->is_string()) {
          targets.push_back({to->get<std::string>(), path + "/to"});
        } else if (to != c.end() && to->is_array() && !to->empty()) {
          for (std::size_t k = 0; k < to->size(); ++k) {
            if (!(*to)[k].is_string())
              diags.error(path + "/to/" + std::to_string(k), "each \"to\" entry must be a string \"block.port\"");
            else
              targets.push_back({(*to)[k].get<std::string>(), path + "/to/" + std::to_string(k)});
          }
        } else {
          diags.error(path + (to == c.end() ? "" : "/to"),
                      "connection needs \"to\": \"block.port\" or a non-empty array of them");
          continue;
        }
        for (auto& [target, tpath] : targets)
          spec.connections.push_back({f->get<std::string>(), target, tpath});
      }
    }
  }

  if (auto sit = j.find("simulation"); sit != j.end())
    spec.simulation = read_simulation_settings(*sit, "/simulation", diags);

  if (auto lit = j.find("log"); lit != j.end()) {
    if (!lit->is_array()) {
      diags.error("/log", std::string("log must be an array of \"block.port\" strings, got ") + type_name(*lit));
    } else {
      for (std::size_t i = 0; i < lit->size(); ++i) {
        const std::string path = "/log/" + std::to_string(i);
        const json& e = (*lit)[i];
        if (e.is_string()) {
          spec.log.push_back({e.get<std::string>(), path});
        } else if (e.is_object()) {
          check_keys(e, path, {"signal", "every"}, "log entry", diags);
          LogSpec l{"", path};
          if (auto sit = e.find("signal"); sit == e.end() || !sit->is_string())
            diags.error(path + "/signal", "a log entry needs \"signal\": \"block.port\"");
          else
            l.signal = sit->get<std::string>();
          if (auto eit = e.find("every"); eit != e.end()) read_every(*eit, path + "/every", l.every, diags);
          if (!l.signal.empty()) spec.log.push_back(l);
        } else {
          diags.error(path, "log entries must be strings \"block.port\" or objects {\"signal\": \"block.port\", "
                            "\"every\": k}");
        }
      }
    }
  }
  if (auto oit = j.find("output"); oit != j.end()) {
    if (!oit->is_object()) {
      diags.error("/output", std::string("output must be an object {\"format\": [...], \"every\": k}, got ") +
                                 type_name(*oit));
    } else {
      check_keys(*oit, "/output", {"format", "every", "compression"}, "output", diags);
      if (auto cit = oit->find("compression"); cit != oit->end()) {
        if (!cit->is_string() || parse_compression(cit->get<std::string>()) < 0)
          diags.error("/output/compression", "compression must be \"none\", \"gzip\" or \"gzip:N\" (N = 1..9), got " +
                                                 brief(*cit));
        else
          spec.compression = cit->get<std::string>();
      }
      if (auto fit = oit->find("format"); fit != oit->end()) {
        const json list = fit->is_string() ? json::array({*fit}) : *fit;
        if (!list.is_array() || list.empty()) {
          diags.error("/output/format", "format must be \"csv\", \"hdf5\", \"mat\" or a list of them");
        } else {
          for (std::size_t i = 0; i < list.size(); ++i) {
            const std::string path = fit->is_string() ? "/output/format" : "/output/format/" + std::to_string(i);
            const std::string f = list[i].is_string() ? list[i].get<std::string>() : "";
            if (results_file_name(f).empty())
              diags.error(path, "unknown format " + brief(list[i]) + " (known: csv, hdf5, mat)");
            else if (std::find(spec.formats.begin(), spec.formats.end(), f) == spec.formats.end())
              spec.formats.push_back(f);
          }
        }
      }
      if (auto eit = oit->find("every"); eit != oit->end()) read_every(*eit, "/output/every", spec.log_every, diags);
    }
  }
  if (auto iit = j.find("interface"); iit != j.end()) {
    spec.has_interface = true;
    if (!iit->is_object()) {
      diags.error("/interface", "interface must be an object with inputs, outputs, params");
    } else {
      check_keys(*iit, "/interface", {"inputs", "outputs", "params"}, "interface", diags);
      auto read_map = [&](const char* key, std::map<std::string, DiagramSpec::Exposed>& out, bool many) {
        auto it = iit->find(key);
        if (it == iit->end()) return;
        const std::string p = std::string("/interface/") + key;
        if (!it->is_object()) {
          diags.error(p, std::string(key) + " must be an object {\"name\": \"block.port\"}");
          return;
        }
        for (auto e = it->begin(); e != it->end(); ++e) {
          const std::string ep = p + "/" + e.key();
          if (!is_valid_name(e.key())) diags.error(ep, "exposed name \"" + e.key() + "\" must be letters, digits, '_' or '-'");
          DiagramSpec::Exposed x;
          x.path = ep;
          if (e->is_string()) {
            x.targets.push_back(e->get<std::string>());
          } else if (many && e->is_array() && !e->empty()) {
            for (const auto& t : *e) {
              if (t.is_string()) x.targets.push_back(t.get<std::string>());
              else diags.error(ep, "targets must be \"block.port\" strings");
            }
          } else {
            diags.error(ep, many ? "must be \"block.port\" or an array of them" : "must be a \"block.port\" string");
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
  if (auto pit = j.find("plugins"); pit != j.end()) {
    if (!pit->is_array()) {
      diags.error("/plugins", std::string("plugins must be an array of shared-library paths, got ") + type_name(*pit));
    } else {
      for (std::size_t i = 0; i < pit->size(); ++i) {
        if (!(*pit)[i].is_string() || (*pit)[i].get<std::string>().empty())
          diags.error("/plugins/" + std::to_string(i), "each plugin must be a non-empty path string");
        else
          spec.plugins.push_back({(*pit)[i].get<std::string>(), "/plugins/" + std::to_string(i)});
      }
    }
  }
  if (auto pit = j.find("plots"); pit != j.end()) {
    if (!pit->is_array())
      diags.error("/plots", std::string("plots must be an array, got ") + type_name(*pit));
    else
      spec.plots = *pit;
  }
  return spec;
}

DiagramSpec read_diagram_file(const std::string& path, Diagnostics& diags) {
  std::error_code ec;
  const fs::path p(path);
  if (!fs::exists(p, ec)) {
    diags.error("", "no such file");
    return {};
  }
  if (fs::is_directory(p, ec)) {
    diags.error("", "is a directory, not a diagram file");
    return {};
  }
  if (!fs::is_regular_file(p, ec)) {
    // A FIFO or a device would block the reader (and ignore signals) or never end.
    diags.error("", "is not a regular file (a pipe, device or socket); blocksim reads diagrams from regular files");
    return {};
  }
  std::ifstream in(p, std::ios::binary);
  if (!in) {
    diags.error("", "cannot be read (permission denied?)");
    return {};
  }
  if (fs::file_size(p, ec) > kMaxDiagramBytes) {
    diags.error("", "is larger than " + std::to_string(kMaxDiagramBytes >> 20) + " MiB; not a diagram");
    return {};
  }
  std::string text(static_cast<std::size_t>(fs::file_size(p, ec)), '\0');  // one copy of the file, no more
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  DiagramSpec spec = parse_diagram(text, path, diags);
  spec.dir = fs::absolute(p, ec).lexically_normal().parent_path();
  spec.sources.push_back({"diagram", fs::weakly_canonical(fs::absolute(p, ec), ec).string(), sha256_hex(text), text.size()});
  return spec;
}

std::unique_ptr<CompiledDiagram> build_diagram(const DiagramSpec& spec,
                                               const BlockRegistry& registry, Diagnostics& diags) {
  const std::size_t before = diags.size();
  Wiring w;
  std::map<std::string, int> index;    // name -> block index in w
  std::map<std::string, std::string> invalid;  // names of blocks that could not be made
  std::map<std::string, std::size_t> first_seen;
  for (std::size_t i = 0; i < spec.blocks.size(); ++i) {
    const BlockSpec& b = spec.blocks[i];
    // Top-level blocks are named by JSON path, blocks out of subsystems by their place in
    // the hierarchy: "controller/estimator.params.L".
    const bool nested = !b.where.empty() && b.where[0] != '/';
    const std::string path = b.where.empty() ? "/blocks/" + std::to_string(i) : b.where;
    const std::string sep = nested ? "." : "/";
    if (!b.name.empty()) {
      auto [it, fresh] = first_seen.emplace(b.name, i);
      if (!fresh) {
        diags.error(path + sep + "name", "duplicate block name \"" + b.name + "\" (first used at " +
                                             spec.blocks[it->second].where + ")");
        continue;
      }
    }
    if (!b.valid) {
      if (!b.name.empty()) invalid[b.name] = b.type;
      continue;
    }
    if (!b.subsystem.empty()) {  // a subsystem that could not be flattened (reported there)
      invalid[b.name] = b.type;
      continue;
    }
    const BlockType* type = registry.find(b.type);
    if (!type) {
      diags.error(path + sep + "type", "unknown block type \"" + b.type +
                                           "\" (`blocksim blocks` lists the known types)");
      invalid[b.name] = b.type;
      continue;
    }
    Diagnostics pd;
    auto params = Params::validate(type->params, b.params, path + sep + "params", pd);
    for (auto item : pd.items()) {
      if (nested && item.path.rfind(path + ".params/", 0) == 0)
        item.path = path + ".params." + item.path.substr(path.size() + 8);
      diags.add(item);
    }
    if (!params) {
      invalid[b.name] = b.type;
      continue;
    }
    try {
      BlockPtr blk(type->make(*params).release(), BlockDeleter{type->library});
      index[b.name] = static_cast<int>(w.blocks.size());
      w.names.push_back(b.name);
      w.types.push_back(b.type);
      w.sources.emplace_back(static_cast<std::size_t>(blk->num_inputs()));
      w.blocks.push_back(std::move(blk));
    } catch (const ParamError& e) {
      diags.error(path + sep + "params" + sep + e.param(), "block \"" + b.name + "\": " + e.what());
      invalid[b.name] = b.type;
    } catch (const std::exception& e) {
      diags.error(path, "block \"" + b.name + "\" (" + b.type + ") cannot be made: " + e.what());
      invalid[b.name] = b.type;
    } catch (...) {  // a plugin may throw anything
      diags.error(path, "block \"" + b.name + "\" (" + b.type + ") cannot be made: its constructor threw a "
                        "non-standard exception (" + type->origin + ")");
      invalid[b.name] = b.type;
    }
  }

  auto port_list = [](const Block& blk, bool outputs) {
    std::string s;
    const int n = outputs ? blk.num_outputs() : blk.num_inputs();
    for (int i = 0; i < n; ++i)
      s += (s.empty() ? "" : ", ") + (outputs ? blk.output_port(i).name : blk.input_port(i).name);
    return s.empty() ? std::string("none") : s;
  };
  // Resolves "block.port"; false (with a diagnostic unless the block itself was bad).
  auto resolve = [&](const std::string& ref, bool output, const std::string& path, PortId& out) {
    std::string bn, pn;
    if (!split_port_ref(ref, bn, pn)) {
      diags.error(path, "\"" + ref + "\" is not of the form \"block.port\"");
      return false;
    }
    auto it = index.find(bn);
    if (it == index.end()) {
      if (!invalid.count(bn)) diags.error(path, "no block named \"" + bn + "\" (in \"" + ref + "\")");
      return false;
    }
    const Block& blk = *w.blocks[static_cast<std::size_t>(it->second)];
    const int p = output ? blk.find_output(pn) : blk.find_input(pn);
    if (p < 0) {
      const std::string& type = w.types[static_cast<std::size_t>(it->second)];
      diags.error(path, "block \"" + bn + "\" (" + type + ") has no " +
                            (output ? "output" : "input") + " port \"" + pn + "\" (" +
                            (output ? "outputs: " : "inputs: ") + port_list(blk, output) + ")");
      return false;
    }
    out = {it->second, p};
    return true;
  };

  std::map<std::pair<int, int>, std::string> driven_by;  // input -> "from (path)"
  std::vector<std::string> excused;  // inputs whose source was already reported (not "unconnected")
  bool incomplete = false;
  for (const auto& c : spec.connections) {
    const std::string from_path = c.path.substr(0, c.path.find("/to")) + "/from";
    PortId src, dst;
    const bool ok_src = resolve(c.from, true, from_path, src);
    const bool ok_dst = resolve(c.to, false, c.path, dst);
    if (!ok_src) excused.push_back(c.to);
    if (!ok_src || !ok_dst) continue;
    const auto& in = w.blocks[static_cast<std::size_t>(dst.block)]->input_port(dst.port);
    const auto& outp = w.blocks[static_cast<std::size_t>(src.block)]->output_port(src.port);
    if (in.size != outp.size) {
      diags.error(c.path, "size mismatch: " + c.from + " has " + std::to_string(outp.size) +
                              " element(s), " + c.to + " expects " + std::to_string(in.size));
      continue;
    }
    auto [it, fresh] = driven_by.emplace(std::make_pair(dst.block, dst.port),
                                         c.from + " (" + from_path + ")");
    if (!fresh) {
      diags.error(c.path, "input " + c.to + " is driven twice: by " + it->second + " and by " +
                              c.from + " (" + from_path + ")");
      continue;
    }
    w.sources[static_cast<std::size_t>(dst.block)][static_cast<std::size_t>(dst.port)] = src;
  }

  for (std::size_t b = 0; b < w.blocks.size(); ++b) {
    const Block& blk = *w.blocks[b];
    for (int i = 0; i < blk.num_inputs(); ++i) {
      if (w.sources[b][static_cast<std::size_t>(i)].valid() || blk.input_port(i).optional) continue;
      if (std::find(excused.begin(), excused.end(), w.names[b] + "." + blk.input_port(i).name) != excused.end()) {
        incomplete = true;  // its source is reported elsewhere; the diagram cannot be built
        continue;
      }
      const std::size_t spec_index = first_seen[w.names[b]];
      const std::string& where = spec.blocks[spec_index].where;
      diags.error(where.empty() ? "/blocks/" + std::to_string(spec_index) : where,
                  "input " + w.names[b] + "." + blk.input_port(i).name + " (" +
                      std::to_string(blk.input_port(i).size) + " element(s)) is not connected");
    }
  }

  const auto loop = find_algebraic_loop(w);
  if (!loop.empty()) {
    std::string cyc;
    for (const auto& p : loop)
      cyc += w.names[static_cast<std::size_t>(p.block)] + "." +
             w.blocks[static_cast<std::size_t>(p.block)]->output_port(p.port).name + " -> ";
    cyc += w.names[static_cast<std::size_t>(loop.front().block)] + "." +
           w.blocks[static_cast<std::size_t>(loop.front().block)]->output_port(loop.front().port).name;
    diags.error("/connections", "algebraic loop (each output feeds the next directly): " + cyc +
                                    "; break it with a block that has state (an integrator, a filter)");
  }

  std::vector<PortId> logs;
  std::vector<int> every;
  for (const auto& l : spec.log) {
    PortId p;
    if (resolve(l.signal, true, l.path, p)) {
      logs.push_back(p);
      every.push_back(l.every > 0 ? l.every : spec.log_every);
    }
  }
  if (spec.log.empty()) every.push_back(spec.log_every);

  if (diags.size() != before || incomplete) return nullptr;
  if (w.blocks.empty() && diags.empty()) {
    diags.error("/blocks", "the diagram has no blocks");
    return nullptr;
  }
  return std::make_unique<CompiledDiagram>(spec.name, std::move(w), logs, every);
}

namespace {
// True when `file` (canonical) lies inside the folder `root` (canonical).
bool is_inside(const fs::path& file, const fs::path& root) {
  auto f = file.begin();
  for (auto r = root.begin(); r != root.end(); ++r, ++f) {
    if (r->empty()) continue;  // a trailing separator
    if (f == file.end() || *f != *r) return false;
  }
  return true;
}
}  // namespace

namespace {
struct FlattenState {
  const LoadOptions& options;
  std::vector<fs::path> roots;  // folders subsystem files may come from (canonical)
  std::size_t made = 0;         // blocks copied out of subsystem files so far, at every level
};
void flatten(DiagramSpec& spec, Diagnostics& diags, FlattenState& st, std::vector<std::string> stack);
}  // namespace

void flatten_subsystems(DiagramSpec& spec, Diagnostics& diags, const LoadOptions& options) {
  FlattenState st{options, {}, 0};
  std::error_code ec;
  st.roots.push_back(fs::weakly_canonical(fs::absolute(spec.dir, ec), ec));
  for (const auto& p : options.include_paths) st.roots.push_back(fs::weakly_canonical(fs::absolute(p, ec), ec));
  flatten(spec, diags, st, {});
}

namespace {
void flatten(DiagramSpec& spec, Diagnostics& diags, FlattenState& st, std::vector<std::string> stack) {
  bool any = false;
  for (const auto& b : spec.blocks) any = any || !b.subsystem.empty();
  if (!any) return;
  const LoadOptions& options = st.options;
  const std::vector<fs::path>& roots = st.roots;
  auto roots_text = [&] {
    std::string t;
    for (const auto& r : roots) t += (t.empty() ? "" : ", ") + r.string();
    return t;
  };
  if (static_cast<int>(stack.size()) >= options.max_subsystem_depth) {
    std::string chain;
    for (std::size_t i = 0; i < stack.size(); ++i)
      if (i < 3 || i + 3 >= stack.size()) chain += stack[i] + " -> ";
      else if (i == 3) chain += "... -> ";
    diags.error("", "subsystems are nested more than " + std::to_string(options.max_subsystem_depth) +
                        " levels deep: " + chain + spec.file);
    return;
  }
  std::vector<BlockSpec> blocks;
  std::vector<ConnectionSpec> connections;
  // Exposed ports of each subsystem, by "sub.port": the inner ports they stand for.
  std::map<std::string, std::vector<std::string>> inputs_of;
  std::map<std::string, std::string> output_of;
  std::map<std::string, std::vector<std::string>> param_of;  // "sub.param" -> inner "block.param"s
  std::map<std::string, std::string> subsystem_path;  // sub name -> its JSON path
  for (const auto& b : spec.blocks) {
    if (b.subsystem.empty()) {
      blocks.push_back(b);
      continue;
    }
    // A subsystem that cannot be flattened stays as an invalid placeholder, so that the
    // connections to it raise no further errors.
    BlockSpec placeholder = b;
    placeholder.valid = false;
    const std::string& path = b.where;
    fs::path file(b.subsystem);
    if (file.is_relative()) file = spec.dir / file;
    std::error_code ec;
    const std::string canonical = fs::weakly_canonical(file, ec).string();
    std::string chain;
    for (const auto& s : stack) chain += s + " -> ";
    if (file.extension() != ".json") {
      diags.error(path + "/subsystem", "subsystem \"" + b.name + "\": \"" + b.subsystem +
                                           "\" is not a .json file (subsystems are diagram files ending in .json)");
      blocks.push_back(placeholder);
      continue;
    }
    {
      bool inside = false;
      for (const auto& r : roots) inside = inside || is_inside(fs::path(canonical), r);
      if (!inside) {
        diags.error(path + "/subsystem", "subsystem \"" + b.name + "\": " + canonical +
                                             " is outside the folders subsystems may come from (" + roots_text() +
                                             "); add its folder with --include-path");
        blocks.push_back(placeholder);
        continue;
      }
    }
    if (std::find(stack.begin(), stack.end(), canonical) != stack.end() || canonical == fs::weakly_canonical(spec.file, ec).string()) {
      diags.error(path + "/subsystem", "subsystem \"" + b.name + "\" includes itself: " + chain +
                                           fs::weakly_canonical(spec.file, ec).string() + " -> " + canonical);
      blocks.push_back(placeholder);
      continue;
    }
    if (st.made > options.max_blocks) {  // already reported: stop reading files at once
      blocks.push_back(placeholder);
      continue;
    }
    Diagnostics inner_diags;
    DiagramSpec inner = read_diagram_file(file.string(), inner_diags);
    std::vector<std::string> inner_stack = stack;
    inner_stack.push_back(fs::weakly_canonical(spec.file, ec).string());
    if (inner_diags.empty()) flatten(inner, inner_diags, st, inner_stack);
    const std::string prefix = "subsystem \"" + b.name + "\" (" + file.string() + "): ";
    for (const auto& d : inner_diags.items()) {
      Diagnostic dd = d;
      dd.message = prefix + (d.line ? std::to_string(d.line) + ":" + std::to_string(d.column) + ": " : (d.path.empty() ? "" : d.path + ": ")) + d.message;
      dd.path = path + "/subsystem";
      dd.line = dd.column = 0;
      diags.add(dd);
    }
    if (!inner_diags.empty()) {
      blocks.push_back(placeholder);
      continue;
    }
    if (!inner.has_interface)
      diags.error(path + "/subsystem", prefix + "the file has no \"interface\" (inputs, outputs, params it exposes)");
    // The files it was made from, and the plugins it asks for (relative to its own folder).
    for (auto src : inner.sources) {
      if (src.role == "diagram") src.role = "subsystem";
      bool seen = false;
      for (const auto& have : spec.sources) seen = seen || (have.path == src.path && have.role == src.role);
      if (!seen) spec.sources.push_back(std::move(src));
    }
    for (const auto& pl : inner.plugins) {
      fs::path pf(pl.signal);
      if (pf.is_relative()) pf = inner.dir / pf;
      const std::string abs = pf.lexically_normal().string();
      bool seen = false;
      for (const auto& have : spec.plugins) seen = seen || have.signal == abs;
      if (!seen) spec.plugins.push_back({abs, path + "/subsystem"});
    }
    // Parameter overrides.
    std::map<std::string, std::size_t> inner_index;
    for (std::size_t i = 0; i < inner.blocks.size(); ++i) inner_index[inner.blocks[i].name] = i;
    if (!b.params.is_object()) continue;
    for (auto it = b.params.begin(); it != b.params.end(); ++it) {
      auto ex = inner.interface_params.find(it.key());
      if (ex == inner.interface_params.end()) {
        std::string known;
        for (const auto& [k, v] : inner.interface_params) known += (known.empty() ? "" : ", ") + k;
        diags.error(path + "/params/" + it.key(), "subsystem \"" + b.name + "\" exposes no parameter \"" + it.key() +
                                                      "\" (exposed: " + (known.empty() ? "none" : known) + ")");
        continue;
      }
      for (const auto& target : ex->second.targets) {
        std::string bn, pn;
        if (!split_port_ref(target, bn, pn) || !inner_index.count(bn)) {
          diags.error(path + "/params/" + it.key(), prefix + ex->second.path + ": \"" + target +
                                                        "\" is not \"block.param\" of a block in the subsystem");
          continue;
        }
        inner.blocks[inner_index[bn]].params[pn] = *it;
      }
    }
    // The inner blocks, renamed into the hierarchy, take the subsystem's place.
    if (st.made > options.max_blocks) {  // an inner level ran out and reported it
      blocks.push_back(placeholder);
      continue;
    }
    st.made += inner.blocks.size();
    if (blocks.size() + inner.blocks.size() > options.max_blocks || st.made > options.max_blocks) {
      st.made = options.max_blocks + 1;
      std::string chain;
      for (const auto& s : stack) chain += s + " -> ";
      diags.error(path + "/subsystem", "subsystem \"" + b.name + "\" (" + file.string() + ") takes the diagram past " +
                                           std::to_string(options.max_blocks) + " blocks made while flattening (include chain: " +
                                           chain + spec.file + " -> " + canonical + ")");
      spec.blocks.clear();
      spec.connections.clear();
      return;
    }
    const std::string pre = b.name + "/";
    for (auto ib : inner.blocks) {
      ib.where = pre + (ib.where.rfind("/blocks/", 0) == 0 ? ib.name : ib.where);
      ib.name = pre + ib.name;
      blocks.push_back(std::move(ib));
    }
    auto rename = [&](const std::string& ref) { return pre + ref; };
    for (auto c : inner.connections) {
      c.from = rename(c.from);
      c.to = rename(c.to);
      c.path = b.name + " (" + file.filename().string() + "): " + c.path;
      connections.push_back(std::move(c));
    }
    for (const auto& [name, ex] : inner.interface_inputs)
      for (const auto& t : ex.targets) inputs_of[b.name + "." + name].push_back(rename(t));
    for (const auto& [name, ex] : inner.interface_outputs) output_of[b.name + "." + name] = rename(ex.targets.front());
    for (const auto& [name, ex] : inner.interface_params)
      for (const auto& t : ex.targets) param_of[b.name + "." + name].push_back(rename(t));
    subsystem_path[b.name] = path;
  }
  // The outer connections, rewired through the exposed ports.
  for (const auto& c : spec.connections) {
    ConnectionSpec r = c;
    std::string bn, pn;
    if (split_port_ref(c.from, bn, pn) && subsystem_path.count(bn)) {
      auto it = output_of.find(c.from);
      if (it == output_of.end()) {
        diags.error(c.path.substr(0, c.path.find("/to")) + "/from", "subsystem \"" + bn + "\" exposes no output \"" + pn + "\"");
        continue;
      }
      r.from = it->second;
    }
    if (split_port_ref(c.to, bn, pn) && subsystem_path.count(bn)) {
      auto it = inputs_of.find(c.to);
      if (it == inputs_of.end()) {
        diags.error(c.path, "subsystem \"" + bn + "\" exposes no input \"" + pn + "\"");
        continue;
      }
      for (const auto& t : it->second) {
        ConnectionSpec rr = r;
        rr.to = t;
        connections.push_back(rr);
      }
      continue;
    }
    connections.push_back(r);
  }
  for (auto& l : spec.log) {
    auto it = output_of.find(l.signal);
    if (it != output_of.end()) l.signal = it->second;
  }
  // This diagram's own interface, when it refers to a subsystem's exposed ports and
  // parameters, now refers to the inner ones (nesting of any depth).
  for (auto& [name, ex] : spec.interface_inputs) {
    std::vector<std::string> t;
    for (const auto& target : ex.targets) {
      auto it = inputs_of.find(target);
      if (it == inputs_of.end()) t.push_back(target);
      else t.insert(t.end(), it->second.begin(), it->second.end());
    }
    ex.targets = t;
  }
  for (auto& [name, ex] : spec.interface_outputs)
    if (auto it = output_of.find(ex.targets.front()); it != output_of.end()) ex.targets.front() = it->second;
  for (auto& [name, ex] : spec.interface_params) {
    std::vector<std::string> t;
    for (const auto& target : ex.targets) {
      auto it = param_of.find(target);
      if (it == param_of.end()) t.push_back(target);
      else t.insert(t.end(), it->second.begin(), it->second.end());
    }
    ex.targets = t;
  }
  spec.blocks = std::move(blocks);
  spec.connections = std::move(connections);
}

}  // namespace

namespace {
void apply_log_options(DiagramSpec& spec, const LoadOptions& options) {
  if (options.log) spec.log = *options.log;
  if (options.log_every) spec.log_every = *options.log_every;
}

// The registry extended with the diagram's own plugins (paths relative to the diagram),
// each recorded in spec.sources with its digest.
const BlockRegistry& with_plugins(DiagramSpec& spec, const BlockRegistry& registry, BlockRegistry& local,
                                  Diagnostics& diags) {
  if (spec.plugins.empty()) return registry;
  local = registry;
  for (const auto& p : spec.plugins) {
    fs::path file(p.signal);
    if (file.is_relative()) file = spec.dir / file;
    try {
      load_plugin(file.string(), local);
      std::error_code ec;
      const std::string canonical = fs::canonical(file, ec).string();
      spec.sources.push_back({"plugin", canonical, sha256_file_hex(canonical), fs::file_size(canonical, ec)});
    } catch (const InputError& e) {
      for (const auto& d : e.diagnostics().items()) diags.error(p.path, d.message);
    }
  }
  return local;
}
}  // namespace

LoadedDiagram load_diagram(const std::string& path, const BlockRegistry& registry, const LoadOptions& options) {
  Diagnostics diags;
  LoadedDiagram out;
  out.spec = read_diagram_file(path, diags);
  apply_log_options(out.spec, options);
  if (diags.empty()) flatten_subsystems(out.spec, diags, options);
  BlockRegistry local;
  const BlockRegistry& reg = with_plugins(out.spec, registry, local, diags);
  if (diags.empty()) out.diagram = build_diagram(out.spec, reg, diags);
  else if (!out.spec.name.empty() || !out.spec.blocks.empty()) build_diagram(out.spec, reg, diags);
  if (!diags.empty()) throw InputError(path, diags);
  return out;
}

LoadedDiagram load_diagram_text(const std::string& text, const BlockRegistry& registry, const std::string& file,
                                const LoadOptions& options) {
  Diagnostics diags;
  LoadedDiagram out;
  out.spec = parse_diagram(text, file, diags);
  std::error_code ec;
  out.spec.dir = fs::absolute(fs::path(file), ec).lexically_normal().parent_path();
  out.spec.sources.push_back({"diagram", file, sha256_hex(text), text.size()});
  apply_log_options(out.spec, options);
  if (diags.empty()) flatten_subsystems(out.spec, diags, options);
  BlockRegistry local;
  const BlockRegistry& reg = with_plugins(out.spec, registry, local, diags);
  if (diags.empty()) out.diagram = build_diagram(out.spec, reg, diags);
  else if (!out.spec.blocks.empty()) build_diagram(out.spec, reg, diags);
  if (!diags.empty()) throw InputError(file, diags);
  return out;
}

nlohmann::ordered_json flattened_diagram_json(const DiagramSpec& spec, const SimulationSettings& settings) {
  using ojson = nlohmann::ordered_json;
  ojson j;
  j["blocksim"] = kDiagramFormatVersion;
  j["name"] = spec.name;
  if (!spec.description.empty()) j["description"] = spec.description;
  ojson sources = ojson::array();
  for (const auto& f : spec.sources)
    sources.push_back({{"role", f.role}, {"path", f.path}, {"sha256", f.sha256}, {"bytes", f.bytes}});
  j["flattened"] = sources;
  ojson blocks = ojson::array();
  for (const auto& b : spec.blocks) {
    ojson e = {{"name", b.name}, {"type", b.type}};
    if (b.params.is_object() && !b.params.empty()) e["params"] = b.params;
    blocks.push_back(std::move(e));
  }
  j["blocks"] = blocks;
  ojson connections = ojson::array();
  for (const auto& c : spec.connections) connections.push_back({{"from", c.from}, {"to", c.to}});
  j["connections"] = connections;
  j["simulation"] = simulation_settings_json(settings);
  if (!spec.log.empty()) {
    ojson log = ojson::array();
    for (const auto& l : spec.log)
      log.push_back(l.every > 0 ? ojson{{"signal", l.signal}, {"every", l.every}} : ojson(l.signal));
    j["log"] = log;
  }
  ojson output = {{"every", spec.log_every}, {"compression", spec.compression}};
  if (!spec.formats.empty()) output["format"] = spec.formats;
  j["output"] = output;
  if (!spec.plots.empty()) j["plots"] = spec.plots;
  if (!spec.plugins.empty()) {
    ojson plugins = ojson::array();
    for (const auto& p : spec.plugins) {
      fs::path f(p.signal);
      if (f.is_relative()) f = spec.dir / f;
      plugins.push_back(f.lexically_normal().string());
    }
    j["plugins"] = plugins;
  }
  return j;
}

}  // namespace blocksim
