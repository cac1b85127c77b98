#include "framework/diagram_loader.hpp"

#include <fstream>
#include <map>
#include <sstream>
#include <system_error>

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

// Refuses pathologically deep nesting before parsing (keeps every later recursive walk safe).
bool check_depth(const std::string& text, Diagnostics& diags) {
  int depth = 0;
  bool in_string = false, escape = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escape) escape = false;
      else if (c == '\\') escape = true;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    else if (c == '[' || c == '{') {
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

bool is_valid_name(const std::string& s) {
  if (s.empty() || s.size() > 200) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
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
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    diags.error("", "the file is empty (expected a JSON object describing a diagram)");
    return spec;
  }
  if (!check_depth(text, diags)) return spec;
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    Diagnostic d;
    line_col(text, e.byte > 0 ? e.byte - 1 : 0, d.line, d.column);
    std::string msg = e.what();
    // nlohmann's text starts with "[json.exception.parse_error.101] parse error at line..":
    // keep its description, we print the position ourselves.
    if (auto p = msg.find(": "); p != std::string::npos) msg = msg.substr(p + 2);
    d.message = "not valid JSON: " + msg;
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
  if (!j.is_object()) {
    diags.error("", std::string("a diagram must be a JSON object, got ") + type_name(j));
    return spec;
  }
  check_keys(j, "", {"blocksim", "name", "description", "blocks", "connections", "simulation",
                     "log", "plots", "plugins"},
             "top-level", diags);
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
      check_keys(b, path, {"name", "type", "params", "description"}, "block", diags);
      auto n = b.find("name");
      if (n == b.end() || !n->is_string()) {
        diags.error(path + (n == b.end() ? "" : "/name"),
                    n == b.end() ? "block without a \"name\""
                                 : std::string("block name must be a string, got ") + type_name(*n));
        bs.valid = false;
      } else if (!is_valid_name(n->get<std::string>())) {
        diags.error(path + "/name", "block name \"" + n->get<std::string>() +
                                        "\" must be 1-200 letters, digits, '_' or '-'");
        bs.valid = false;
      } else {
        bs.name = n->get<std::string>();
      }
      auto t = b.find("type");
      if (t == b.end() || !t->is_string()) {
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
        if (!(*lit)[i].is_string())
          diags.error(path, "log entries must be strings \"block.port\"");
        else
          spec.log.push_back({(*lit)[i].get<std::string>(), path});
      }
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
  std::ifstream in(p, std::ios::binary);
  if (!in) {
    diags.error("", "cannot be read (permission denied?)");
    return {};
  }
  constexpr std::uintmax_t kMaxBytes = 64u << 20;
  if (fs::file_size(p, ec) > kMaxBytes) {
    diags.error("", "is larger than 64 MiB; not a diagram");
    return {};
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  DiagramSpec spec = parse_diagram(ss.str(), path, diags);
  spec.dir = p.parent_path();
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
    const std::string path = "/blocks/" + std::to_string(i);
    if (!b.name.empty()) {
      auto [it, fresh] = first_seen.emplace(b.name, i);
      if (!fresh) {
        diags.error(path + "/name", "duplicate block name \"" + b.name + "\" (first used at /blocks/" +
                                        std::to_string(it->second) + ")");
        continue;
      }
    }
    if (!b.valid) {
      if (!b.name.empty()) invalid[b.name] = b.type;
      continue;
    }
    const BlockType* type = registry.find(b.type);
    if (!type) {
      diags.error(path + "/type", "unknown block type \"" + b.type +
                                      "\" (`blocksim blocks` lists the known types)");
      invalid[b.name] = b.type;
      continue;
    }
    auto params = Params::validate(type->params, b.params, path + "/params", diags);
    if (!params) {
      invalid[b.name] = b.type;
      continue;
    }
    try {
      auto blk = type->make(*params);
      if (type->library) w.libraries.push_back(type->library);
      index[b.name] = static_cast<int>(w.blocks.size());
      w.names.push_back(b.name);
      w.types.push_back(b.type);
      w.sources.emplace_back(static_cast<std::size_t>(blk->num_inputs()));
      w.blocks.push_back(std::move(blk));
    } catch (const ParamError& e) {
      diags.error(path + "/params/" + e.param(), "block \"" + b.name + "\": " + e.what());
      invalid[b.name] = b.type;
    } catch (const std::exception& e) {
      diags.error(path, "block \"" + b.name + "\" (" + b.type + ") cannot be made: " + e.what());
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
  for (const auto& c : spec.connections) {
    const std::string from_path = c.path.substr(0, c.path.find("/to")) + "/from";
    PortId src, dst;
    const bool ok_src = resolve(c.from, true, from_path, src);
    const bool ok_dst = resolve(c.to, false, c.path, dst);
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
      std::size_t spec_index = first_seen[w.names[b]];
      diags.error("/blocks/" + std::to_string(spec_index),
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
  for (const auto& l : spec.log) {
    PortId p;
    if (resolve(l.signal, true, l.path, p)) logs.push_back(p);
  }

  if (diags.size() != before) return nullptr;
  if (w.blocks.empty() && diags.empty()) {
    diags.error("/blocks", "the diagram has no blocks");
    return nullptr;
  }
  return std::make_unique<CompiledDiagram>(spec.name, std::move(w), logs);
}

namespace {
// The registry extended with the diagram's own plugins (paths relative to the diagram).
const BlockRegistry& with_plugins(const DiagramSpec& spec, const BlockRegistry& registry, BlockRegistry& local,
                                  Diagnostics& diags) {
  if (spec.plugins.empty()) return registry;
  local = registry;
  for (const auto& p : spec.plugins) {
    fs::path file(p.signal);
    if (file.is_relative()) file = spec.dir / file;
    try {
      load_plugin(file.string(), local);
    } catch (const InputError& e) {
      for (const auto& d : e.diagnostics().items()) diags.error(p.path, d.message);
    }
  }
  return local;
}
}  // namespace

LoadedDiagram load_diagram(const std::string& path, const BlockRegistry& registry) {
  Diagnostics diags;
  LoadedDiagram out;
  out.spec = read_diagram_file(path, diags);
  BlockRegistry local;
  const BlockRegistry& reg = with_plugins(out.spec, registry, local, diags);
  if (diags.empty()) out.diagram = build_diagram(out.spec, reg, diags);
  else if (!out.spec.name.empty() || !out.spec.blocks.empty()) build_diagram(out.spec, reg, diags);
  if (!diags.empty()) throw InputError(path, diags);
  return out;
}

LoadedDiagram load_diagram_text(const std::string& text, const BlockRegistry& registry,
                                const std::string& file) {
  Diagnostics diags;
  LoadedDiagram out;
  out.spec = parse_diagram(text, file, diags);
  BlockRegistry local;
  const BlockRegistry& reg = with_plugins(out.spec, registry, local, diags);
  if (diags.empty()) out.diagram = build_diagram(out.spec, reg, diags);
  else if (!out.spec.blocks.empty()) build_diagram(out.spec, reg, diags);
  if (!diags.empty()) throw InputError(file, diags);
  return out;
}

}  // namespace blocksim
