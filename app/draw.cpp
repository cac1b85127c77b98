#include "app/draw.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "app/external_tool.hpp"
#include "framework/output/safe_files.hpp"

namespace blocksim {

namespace fs = std::filesystem;

std::string dot_html(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += (static_cast<unsigned char>(c) < 32 || c == 127) ? ' ' : c;
    }
  }
  return out;
}

namespace {

const char* fill_of(BlockRole r) {
  switch (r) {
    case BlockRole::source:
      return "#dbe9f9";  // blue
    case BlockRole::operator_:
      return "#eeeeee";  // grey
    case BlockRole::plant:
      return "#fde2c8";  // orange
    case BlockRole::controller:
      return "#d5efd5";  // green
    case BlockRole::estimator:
      return "#e9dcf7";  // purple
    case BlockRole::sink:
      return "#fff4c2";  // yellow
    case BlockRole::other:
      break;
  }
  return "#ffffff";
}

int depth_of(const std::string& name) { return static_cast<int>(std::count(name.begin(), name.end(), '/')); }

}  // namespace

namespace {

// Writes the DOT text of a diagram: the subsystem clusters (or collapsed instances) with
// their blocks as nodes, then the wires, the feedback ones reversed for the layout.
class DotWriter {
 public:
  DotWriter(const DiagramForDrawing& d, const DrawOptions& o)
      : d_(d), o_(o), w_(d.wiring), nb_(w_.blocks.size()), inst_(d.spec.instances), collapsed_into_(nb_, -1) {
    // The outermost collapsed instance holding a block.
    for (std::size_t b = 0; b < nb_; ++b) {
      for (int k = owner(w_.names[b]); k >= 0; k = owner(inst_[static_cast<std::size_t>(k)].name))
        if (collapsed(static_cast<std::size_t>(k))) collapsed_into_[b] = k;
    }
    for (const auto& l : d.spec.log) logged_.insert(l.signal);
    log_all_ = d.spec.log.empty();
    // The algebraic loop, if any: its output ports, blocks and wires.
    const std::vector<PortId> loop = find_algebraic_loop(w_);
    for (std::size_t i = 0; i < loop.size(); ++i) {
      loop_blocks_.insert(loop[i].block);
      loop_wires_.insert({loop[i].block, loop[(i + 1) % loop.size()].block});
    }
  }

  std::string write() {
    dot_ << "digraph blocksim {\n"
         << "  graph [rankdir=LR, newrank=true, nodesep=0.25, ranksep=0.5, fontname=\"Helvetica\", fontsize=12, "
            "labelloc=t, label=<"
         << dot_html(d_.spec.name) << ">];\n"
         << "  node [shape=plain, fontname=\"Helvetica\", fontsize=10];\n"
         << "  edge [fontname=\"Helvetica\", fontsize=9, arrowsize=0.7];\n";

    emit(-1, "  ");
    emit_edges();
    dot_ << "}\n";
    return dot_.str();
  }

 private:
  // The innermost instance holding `name`, or -1.
  int owner(const std::string& name) const {
    int best = -1;
    for (std::size_t k = 0; k < inst_.size(); ++k)
      if (name.rfind(inst_[k].name + "/", 0) == 0 &&
          (best < 0 || inst_[k].name.size() > inst_[static_cast<std::size_t>(best)].name.size()))
        best = static_cast<int>(k);
    return best;
  }
  bool collapsed(std::size_t k) const { return !o_.flat && o_.depth >= 0 && depth_of(inst_[k].name) >= o_.depth; }
  std::string block_node(std::size_t b, const std::string& indent) const;
  std::string instance_node(std::size_t k, const std::string& indent) const;
  // Nodes, inside their clusters.
  void emit(int parent, const std::string& indent);
  // Endpoints: a block's port, or a collapsed subsystem's exposed port.
  std::string out_end(const PortId& p) const;
  std::string in_end(std::size_t b, int port) const;
  // Feedback edges: those that close a cycle in a depth-first walk from the sources (blocks
  // with no driven input first, in diagram order) are reversed for the layout.
  std::set<std::pair<std::size_t, std::size_t>> feedback_edges() const;
  void emit_edges();

  const DiagramForDrawing& d_;
  const DrawOptions& o_;
  const Wiring& w_;
  const std::size_t nb_;
  const std::vector<SubsystemInstance>& inst_;
  std::vector<int> collapsed_into_;  // block -> instance drawn as one node
  std::set<std::string> logged_;     // logged outputs
  bool log_all_ = false;
  std::set<int> loop_blocks_;
  std::set<std::pair<int, int>> loop_wires_;  // (from block, to block)
  std::ostringstream dot_;
};

std::string DotWriter::block_node(std::size_t b, const std::string& indent) const {
  const Block& blk = *w_.blocks[b];
  const bool red = loop_blocks_.count(static_cast<int>(b)) > 0;
  std::ostringstream t;
  t << indent << "n" << b << " [label=<<table border=\"" << (red ? 3 : 1) << "\" cellborder=\"0\" cellspacing=\"0\" "
    << "cellpadding=\"3\" bgcolor=\"" << fill_of(b < d_.roles.size() ? d_.roles[b] : BlockRole::other) << "\""
    << (red ? " color=\"red\"" : "") << ">";
  const std::string name = o_.flat ? w_.names[b] : w_.names[b].substr(w_.names[b].rfind('/') + 1);
  t << "<tr><td colspan=\"2\"><b>" << dot_html(name) << "</b><br/><font point-size=\"8\">" << dot_html(w_.types[b])
    << "</font></td></tr>";
  const int rows = std::max(blk.num_inputs(), blk.num_outputs());
  for (int r = 0; r < rows; ++r) {
    t << "<tr>";
    if (r < blk.num_inputs())
      t << "<td port=\"i" << r << "\" align=\"left\">" << dot_html(blk.input_port(r).name) << "</td>";
    else
      t << "<td></td>";
    if (r < blk.num_outputs()) {
      const auto& op = blk.output_port(r);
      const bool is_logged = !log_all_ && logged_.count(w_.names[b] + "." + op.name);
      t << "<td port=\"o" << r << "\" align=\"right\"" << (is_logged ? " bgcolor=\"#ffe866\"" : "") << ">"
        << dot_html(op.name) << "</td>";
    } else {
      t << "<td></td>";
    }
    t << "</tr>";
  }
  t << "</table>>];\n";
  return t.str();
}

std::string DotWriter::instance_node(std::size_t k, const std::string& indent) const {
  const SubsystemInstance& s = inst_[k];
  std::ostringstream t;
  t << indent << "s" << k << " [label=<<table border=\"1\" style=\"rounded\" cellborder=\"0\" cellspacing=\"0\" "
    << "cellpadding=\"3\" bgcolor=\"#f7f7f7\"><tr><td colspan=\"2\"><b>"
    << dot_html(s.name.substr(s.name.rfind('/') + 1)) << "</b><br/><font point-size=\"8\">subsystem "
    << dot_html(fs::path(s.file).filename().string()) << "</font></td></tr>";
  std::vector<std::string> ins, outs;
  for (const auto& [n, _] : s.inputs) ins.push_back(n);
  for (const auto& [n, _] : s.outputs) outs.push_back(n);
  const std::size_t rows = std::max(ins.size(), outs.size());
  for (std::size_t r = 0; r < rows; ++r) {
    t << "<tr>"
      << (r < ins.size() ? "<td port=\"i" + std::to_string(r) + "\" align=\"left\">" + dot_html(ins[r]) + "</td>"
                         : "<td></td>")
      << (r < outs.size() ? "<td port=\"o" + std::to_string(r) + "\" align=\"right\">" + dot_html(outs[r]) + "</td>"
                          : "<td></td>")
      << "</tr>";
  }
  t << "</table>>];\n";
  return t.str();
}

void DotWriter::emit(int parent, const std::string& indent) {
  for (std::size_t k = 0; k < inst_.size(); ++k) {
    if (o_.flat || owner(inst_[k].name) != parent) continue;
    if (collapsed(k)) {
      dot_ << instance_node(k, indent);
      continue;
    }
    dot_ << indent << "subgraph cluster_" << k << " {\n"
         << indent << "  graph [style=\"rounded,dashed\", color=\"#777777\", fontsize=10, labeljust=l, label=<"
         << dot_html(inst_[k].name.substr(inst_[k].name.rfind('/') + 1)) << " <font point-size=\"8\">("
         << dot_html(fs::path(inst_[k].file).filename().string()) << ")</font>>];\n";
    emit(static_cast<int>(k), indent + "  ");
    dot_ << indent << "}\n";
  }
  for (std::size_t b = 0; b < nb_; ++b)
    if (collapsed_into_[b] < 0 && (o_.flat ? parent < 0 : owner(w_.names[b]) == parent)) dot_ << block_node(b, indent);
}

std::string DotWriter::out_end(const PortId& p) const {
  const std::size_t b = static_cast<std::size_t>(p.block);
  if (collapsed_into_[b] < 0) return "n" + std::to_string(b) + ":o" + std::to_string(p.port) + ":e";
  const SubsystemInstance& s = inst_[static_cast<std::size_t>(collapsed_into_[b])];
  const std::string ref = w_.names[b] + "." + w_.blocks[b]->output_port(p.port).name;
  int r = 0;
  for (const auto& [n, t] : s.outputs) {
    if (t == ref) return "s" + std::to_string(collapsed_into_[b]) + ":o" + std::to_string(r) + ":e";
    ++r;
  }
  return "s" + std::to_string(collapsed_into_[b]);
}

std::string DotWriter::in_end(std::size_t b, int port) const {
  if (collapsed_into_[b] < 0) return "n" + std::to_string(b) + ":i" + std::to_string(port) + ":w";
  const SubsystemInstance& s = inst_[static_cast<std::size_t>(collapsed_into_[b])];
  const std::string ref = w_.names[b] + "." + w_.blocks[b]->input_port(port).name;
  int r = 0;
  for (const auto& [n, ts] : s.inputs) {
    if (std::find(ts.begin(), ts.end(), ref) != ts.end())
      return "s" + std::to_string(collapsed_into_[b]) + ":i" + std::to_string(r) + ":w";
    ++r;
  }
  return "s" + std::to_string(collapsed_into_[b]);
}

std::set<std::pair<std::size_t, std::size_t>> DotWriter::feedback_edges() const {
  std::vector<std::vector<std::size_t>> next(nb_);
  std::vector<bool> has_input(nb_, false);
  for (std::size_t b = 0; b < nb_; ++b)
    for (const auto& src : w_.sources[b])
      if (src.valid()) {
        next[static_cast<std::size_t>(src.block)].push_back(b);
        has_input[b] = true;
      }
  std::set<std::pair<std::size_t, std::size_t>> back;
  std::vector<int> state(nb_, 0);  // 0 unseen, 1 on the stack, 2 done
  std::function<void(std::size_t)> dfs = [&](std::size_t u) {
    state[u] = 1;
    for (std::size_t v : next[u]) {
      if (state[v] == 1)
        back.insert({u, v});
      else if (state[v] == 0)
        dfs(v);
    }
    state[u] = 2;
  };
  for (int pass = 0; pass < 2; ++pass)
    for (std::size_t b = 0; b < nb_; ++b)
      if (state[b] == 0 && (pass == 1 || !has_input[b])) dfs(b);

  return back;
}

void DotWriter::emit_edges() {
  const std::set<std::pair<std::size_t, std::size_t>> back = feedback_edges();
  std::set<std::string> drawn;  // one edge per pair of endpoints (an exposed input feeding two inner ones)
  for (std::size_t b = 0; b < nb_; ++b) {
    for (std::size_t i = 0; i < w_.sources[b].size(); ++i) {
      const PortId& src = w_.sources[b][i];
      if (!src.valid()) continue;
      const std::size_t a = static_cast<std::size_t>(src.block);
      if (collapsed_into_[a] >= 0 && collapsed_into_[a] == collapsed_into_[b]) continue;  // inside one drawn block
      const std::string from = out_end(src), to = in_end(b, static_cast<int>(i));
      if (!drawn.insert(from + ">" + to).second) continue;
      const auto& op = w_.blocks[a]->output_port(src.port);
      const bool red = loop_wires_.count({src.block, static_cast<int>(b)}) > 0;
      const std::string attrs = "label=<" + dot_html(op.name) + " [" + std::to_string(op.size) + "]>" +
                                (red ? ", color=\"red\", fontcolor=\"red\", penwidth=2" : "");
      if (back.count({a, b}))  // drawn from the later block back to the earlier one
        dot_ << "  " << to << " -> " << from << " [dir=back, " << attrs << "];\n";
      else
        dot_ << "  " << from << " -> " << to << " [" << attrs << "];\n";
    }
  }
}

}  // namespace

std::string diagram_dot(const DiagramForDrawing& d, const DrawOptions& o) { return DotWriter(d, o).write(); }

void write_drawing(const std::string& dot, const fs::path& out) {
  const std::string ext = out.extension().string();
  std::error_code ec;
  if (out.has_parent_path()) fs::create_directories(out.parent_path(), ec);
  if (ext == ".dot" || ext == ".gv") {
    write_file_atomically(out, dot);  // a link at `out` is replaced, not written through
    return;
  }
  if (ext != ".svg" && ext != ".png" && ext != ".pdf")
    throw std::runtime_error(out.string() + ": the drawing is written as .svg, .png, .pdf or .dot");
  // The DOT text and Graphviz's output both go to names of their own beside `out`; the
  // drawing is renamed over `out` once dot succeeded.
  const fs::path src = write_temp_beside(out, dot);
  const fs::path drawn = temp_name_beside(out);
  auto cleanup = [&] {
    ::unlink(src.c_str());
    ::unlink(drawn.c_str());
  };
  try {
    run_external_tool({"dot", "-T" + ext.substr(1), "-o", drawn.string(), src.string()},
                      "install Graphviz with `apt-get install graphviz`, or write the DOT text with --out FILE.dot");
    if (::rename(drawn.c_str(), out.c_str()) != 0)
      throw std::runtime_error("cannot rename " + drawn.string() + " to " + out.string() + ": " + std::strerror(errno));
  } catch (...) {
    cleanup();
    throw;
  }
  cleanup();
}

}  // namespace blocksim
