#include "framework/loader/flatten_subsystems.hpp"

#include <algorithm>
#include <map>
#include <set>
#include <system_error>
#include <tuple>

#include "framework/loader/parse_diagram.hpp"

namespace blocksim {

namespace fs = std::filesystem;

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
  if (options.as_subsystem && spec.has_interface) {
    // Checked on its own: the defaults feed their inputs, the other exposed inputs are free.
    spec.as_subsystem = true;
    for (const auto& [name, ex] : spec.interface_inputs) {
      if (ex.default_source.empty())
        for (const auto& t : ex.targets) spec.free_inputs.emplace(t, Origin(ex.path));
      else
        for (const auto& t : ex.targets)
          spec.connections.push_back({ex.default_source, t, Origin(ex.path / "default"), Origin(ex.path)});
    }
  }
}

namespace {

// One level of flattening: the subsystem instances of `spec` replaced by their blocks
// (each inner file flattened first), the connections rewired through the exposed ports,
// and this diagram's own interface pointed at the inner ports.
class LevelFlattener {
 public:
  LevelFlattener(DiagramSpec& spec, Diagnostics& diags, FlattenState& st, std::vector<std::string> stack)
      : spec_(spec), diags_(diags), st_(st), stack_(std::move(stack)) {}

  void run() {
    bool any = false;
    for (const auto& b : spec_.blocks) any = any || (b.valid && !b.subsystem.empty());
    if (!any || too_deep()) return;
    if (!fits()) {  // past the block limit: nothing of the diagram is kept
      spec_.blocks.clear();
      spec_.connections.clear();
      return;
    }
    for (const auto& b : spec_.blocks) {
      throw_if_stopped(st_.options.stop, "flattening subsystems");
      if (b.subsystem.empty() || !b.valid) {  // a block, or an instance already reported as malformed
        blocks_.push_back(b);
        continue;
      }
      if (!expand(b)) {  // past the block limit: nothing of the diagram is kept
        spec_.blocks.clear();
        spec_.connections.clear();
        return;
      }
    }
    rewire_connections();
    rewrite_interface();
    spec_.blocks = std::move(blocks_);
    spec_.connections = std::move(connections_);
  }

 private:
  std::string roots_text() const {
    std::string t;
    for (const auto& r : st_.roots) t += (t.empty() ? "" : ", ") + r.string();
    return t;
  }
  std::string chain() const {
    std::string c;
    for (const auto& s : stack_) c += s + " -> ";
    return c;
  }
  bool too_deep();
  // The subsystem's file, or "" after reporting why it cannot be used (not .json, outside
  // the allowed folders, including itself).
  fs::path usable_file(const BlockSpec& b, std::string& canonical, Diagnostics& diags);
  // Replaces instance b by its blocks; false when the diagram went past the block limit.
  bool expand(const BlockSpec& b);
  // The inner file read and flattened, its problems reported under b; false when it had some.
  bool read_inner(const BlockSpec& b, const fs::path& file, const std::string& canonical, DiagramSpec& inner);
  // A subsystem file as this level's instances use it: read and flattened once (every
  // instance of a level has the same include chain, so the same result), with its problems.
  struct InnerFile {
    DiagramSpec spec;
    Diagnostics diags;
  };
  const InnerFile& inner_file(const fs::path& file, const std::string& canonical);
  // The blocks this level flattens to, counted before any is made: false (reported) when
  // that takes the diagram past the block limit.
  bool fits();
  // The files the inner diagram was made from, and the plugins it asks for.
  void take_sources(const BlockSpec& b, const fs::path& file, const DiagramSpec& inner);
  // The instance's "params": exposed parameters, and "block.param" of any inner block.
  void apply_params(const BlockSpec& b, const std::string& prefix, DiagramSpec& inner);
  // The inner blocks and connections renamed into the hierarchy, with their exposed ports.
  void splice(const BlockSpec& b, const fs::path& file, DiagramSpec& inner);
  void rewire_connections();
  void rewrite_interface();

  DiagramSpec& spec_;
  Diagnostics& diags_;
  FlattenState& st_;
  const std::vector<std::string> stack_;
  std::vector<BlockSpec> blocks_;
  std::vector<ConnectionSpec> connections_;
  // Exposed ports of each subsystem, by "sub.port": the inner ports they stand for.
  std::map<std::string, std::vector<std::string>> inputs_of_;
  std::map<std::string, std::string> output_of_;
  std::map<std::string, std::vector<std::string>> param_of_;  // "sub.param" -> inner "block.param"s
  std::map<std::string, JsonPath> subsystem_path_;            // sub name -> its JSON path
  // "sub.port" -> the inner output that feeds it when nothing outside does, and where that is said.
  std::map<std::string, std::pair<std::string, Origin>> default_of_;
  std::set<std::string> fed_;  // exposed inputs connected here (or passed on by this diagram's interface)
  std::map<std::string, InnerFile> inner_files_;  // by canonical path
};

void flatten(DiagramSpec& spec, Diagnostics& diags, FlattenState& st, std::vector<std::string> stack) {
  LevelFlattener(spec, diags, st, std::move(stack)).run();
}

bool LevelFlattener::too_deep() {
  const LoadOptions& options = st_.options;
  const std::vector<std::string>& stack = stack_;
  if (static_cast<int>(stack.size()) < options.max_subsystem_depth) return false;
  std::string chain;
  for (std::size_t i = 0; i < stack.size(); ++i)
    if (i < 3 || i + 3 >= stack.size())
      chain += stack[i] + " -> ";
    else if (i == 3)
      chain += "... -> ";
  diags_.error("", "subsystems are nested more than " + std::to_string(options.max_subsystem_depth) +
                       " levels deep: " + chain + spec_.file);
  return true;
}

fs::path LevelFlattener::usable_file(const BlockSpec& b, std::string& canonical, Diagnostics& diags) {
  const JsonPath& path = b.origin.path;
  fs::path file(b.subsystem);
  if (file.is_relative()) file = spec_.dir / file;
  std::error_code ec;
  canonical = fs::weakly_canonical(file, ec).string();
  if (file.extension() != ".json") {
    diags.error(path / "subsystem", "subsystem \"" + b.name + "\": \"" + b.subsystem +
                                        "\" is not a .json file (subsystems are diagram files ending in .json)");
    return {};
  }
  bool inside = false;
  for (const auto& r : st_.roots) inside = inside || is_inside(fs::path(canonical), r);
  if (!inside) {
    diags.error(path / "subsystem", "subsystem \"" + b.name + "\": " + canonical +
                                        " is outside the folders subsystems may come from (" + roots_text() +
                                        "); add its folder with --include-path");
    return {};
  }
  const std::string self = fs::weakly_canonical(spec_.file, ec).string();
  if (std::find(stack_.begin(), stack_.end(), canonical) != stack_.end() || canonical == self) {
    diags.error(path / "subsystem",
                "subsystem \"" + b.name + "\" includes itself: " + chain() + self + " -> " + canonical);
    return {};
  }
  return file;
}

bool LevelFlattener::fits() {
  const std::size_t limit = st_.options.max_blocks;
  if (st_.made > limit) return false;  // reported where it happened
  std::size_t total = 0;
  for (const auto& b : spec_.blocks) {
    throw_if_stopped(st_.options.stop, "flattening subsystems");
    std::string canonical;
    Diagnostics quiet;  // a file that cannot be used is reported when its instance is expanded
    const fs::path file = b.subsystem.empty() || !b.valid ? fs::path() : usable_file(b, canonical, quiet);
    const InnerFile* f = file.empty() ? nullptr : &inner_file(file, canonical);
    total += f && f->diags.empty() ? f->spec.blocks.size() : 1;
    if (st_.made > limit) {  // the inner file went past it: its report, once, under this instance
      DiagramSpec unused;
      read_inner(b, file, canonical, unused);
      return false;
    }
    if (st_.made + total > limit) {
      st_.made = limit + 1;
      diags_.error(b.origin.path / "subsystem", "subsystem \"" + b.name + "\" (" + file.string() +
                                                    ") takes the diagram past " + std::to_string(limit) +
                                                    " blocks made while flattening (include chain: " + chain() +
                                                    spec_.file + " -> " + canonical + "; counted before any was made)");
      return false;
    }
  }
  return true;
}

bool LevelFlattener::expand(const BlockSpec& b) {
  const LoadOptions& options = st_.options;
  // A subsystem that cannot be flattened stays as an invalid placeholder, so that the
  // connections to it raise no further errors.
  BlockSpec placeholder = b;
  placeholder.valid = false;
  const JsonPath& path = b.origin.path;
  std::string canonical;
  const fs::path file = usable_file(b, canonical, diags_);
  DiagramSpec inner;
  // st_.made past the limit: already reported, stop reading files at once.
  if (file.empty() || st_.made > options.max_blocks || !read_inner(b, file, canonical, inner)) {
    blocks_.push_back(placeholder);
    return true;
  }
  const std::string prefix = "subsystem \"" + b.name + "\" (" + file.string() + "): ";
  if (!inner.has_interface)
    diags_.error(path / "subsystem", prefix + "the file has no \"interface\" (inputs, outputs, params it exposes)");
  take_sources(b, file, inner);
  if (!b.params.is_object()) return true;
  apply_params(b, prefix, inner);
  // The inner blocks, renamed into the hierarchy, take the subsystem's place.
  if (st_.made > options.max_blocks) {  // an inner level ran out and reported it
    blocks_.push_back(placeholder);
    return true;
  }
  st_.made += inner.blocks.size();
  if (blocks_.size() + inner.blocks.size() > options.max_blocks || st_.made > options.max_blocks) {
    st_.made = options.max_blocks + 1;
    diags_.error(path / "subsystem", "subsystem \"" + b.name + "\" (" + file.string() + ") takes the diagram past " +
                                         std::to_string(options.max_blocks) +
                                         " blocks made while flattening (include chain: " + chain() + spec_.file +
                                         " -> " + canonical + ")");
    return false;
  }
  splice(b, file, inner);
  return true;
}

const LevelFlattener::InnerFile& LevelFlattener::inner_file(const fs::path& file, const std::string& canonical) {
  if (auto it = inner_files_.find(canonical); it != inner_files_.end()) return it->second;
  InnerFile& f = inner_files_[canonical];
  std::error_code ec;
  f.spec = read_diagram_file(file.string(), f.diags, st_.options.file_cache.get());
  std::vector<std::string> inner_stack = stack_;
  inner_stack.push_back(fs::weakly_canonical(spec_.file, ec).string());
  if (f.diags.empty()) flatten(f.spec, f.diags, st_, inner_stack);
  return f;
}

bool LevelFlattener::read_inner(const BlockSpec& b, const fs::path& file, const std::string& canonical,
                                DiagramSpec& inner) {
  const JsonPath& path = b.origin.path;
  const InnerFile& f = inner_file(file, canonical);
  const Diagnostics& inner_diags = f.diags;
  inner = f.spec;
  const std::string prefix = "subsystem \"" + b.name + "\" (" + file.string() + "): ";
  for (const auto& d : inner_diags.items()) {
    Diagnostic dd = d;
    dd.message = prefix +
                 (d.line ? std::to_string(d.line) + ":" + std::to_string(d.column) + ": "
                         : (d.path.empty() ? "" : d.path + ": ")) +
                 d.message;
    dd.path = (path / "subsystem").str();
    dd.line = dd.column = 0;
    diags_.add(dd);
  }
  return inner_diags.empty();
}

void LevelFlattener::take_sources(const BlockSpec& b, const fs::path& file, const DiagramSpec& inner) {
  DiagramSpec& spec = spec_;
  const JsonPath& path = b.origin.path;
  for (auto src : inner.sources) {
    if (src.role == "diagram") src.role = "subsystem";
    bool seen = false;
    for (const auto& have : spec.sources) seen = seen || (have.path == src.path && have.role == src.role);
    if (!seen) spec.sources.push_back(std::move(src));
  }
  for (const auto& pl : inner.plugins) {
    fs::path pf(pl.file);
    if (pf.is_relative()) pf = inner.dir / pf;
    const std::string abs = pf.lexically_normal().string();
    bool seen = false;
    for (const auto& have : spec.plugins) seen = seen || have.file == abs;
    if (!seen) spec.plugins.push_back({abs, pl.at.through(b.name, file.string(), path)});
  }
}

void LevelFlattener::apply_params(const BlockSpec& b, const std::string& prefix, DiagramSpec& inner) {
  Diagnostics& diags = diags_;
  const JsonPath& path = b.origin.path;
  std::map<std::string, std::size_t> inner_index;
  for (std::size_t i = 0; i < inner.blocks.size(); ++i) inner_index[inner.blocks[i].name] = i;
  std::vector<std::tuple<std::size_t, std::string, const nlohmann::json*>> direct;  // applied last: they win
  for (auto it = b.params.begin(); it != b.params.end(); ++it) {
    // "block.param" (or "inner_sub/block.param") sets any inner block's parameter, exposed or not.
    if (std::string bn, pn; split_port_ref(it.key(), bn, pn)) {
      auto ib = inner_index.find(bn);
      if (ib == inner_index.end()) {
        std::vector<std::string> names;
        for (const auto& [n, i] : inner_index) names.push_back(n);
        std::string list;
        for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
        diags.error(path / "params" / it.key(), "subsystem \"" + b.name + "\" has no block \"" + bn + "\"" +
                                                    did_you_mean(bn, names) + " (its blocks: " + list + ")");
        continue;
      }
      direct.emplace_back(ib->second, pn, &*it);  // an unknown pn is reported when the block is made
      continue;
    }
    auto ex = inner.interface_params.find(it.key());
    if (ex == inner.interface_params.end()) {
      // Every name that could be meant: the exposed parameters and the sampling keys.
      std::vector<std::string> names = {"sample_time", "method", "substeps"};
      std::string known;
      for (const auto& [k, v] : inner.interface_params) {
        names.push_back(k);
        known += (known.empty() ? "" : ", ") + k;
      }
      diags.error(path / "params" / it.key(), "subsystem \"" + b.name + "\" exposes no parameter \"" + it.key() + "\"" +
                                                  did_you_mean(it.key(), names) +
                                                  " (exposed: " + (known.empty() ? "none" : known) +
                                                  "; its sampling: sample_time, method, substeps; any inner "
                                                  "parameter is set as \"block.param\")");
      continue;
    }
    for (const auto& target : ex->second.targets) {
      std::string bn, pn;
      if (!split_port_ref(target, bn, pn) || !inner_index.count(bn)) {
        diags.error(path / "params" / it.key(), prefix + ex->second.path.str() + ": \"" + target +
                                                    "\" is not \"block.param\" of a block in the subsystem");
        continue;
      }
      inner.blocks[inner_index[bn]].params[pn] = *it;
    }
  }
  for (const auto& [i, pn, v] : direct) inner.blocks[i].params[pn] = *v;
}

void LevelFlattener::splice(const BlockSpec& b, const fs::path& file, DiagramSpec& inner) {
  DiagramSpec& spec = spec_;
  const JsonPath& path = b.origin.path;
  const std::string pre = b.name + "/";
  for (auto ib : inner.blocks) {
    ib.origin = ib.origin.through(b.name, file.string(), path);
    ib.name = pre + ib.name;
    blocks_.push_back(std::move(ib));
  }
  auto rename = [&](const std::string& ref) { return pre + ref; };
  for (auto c : inner.connections) {
    c.from = rename(c.from);
    c.to = rename(c.to);
    c.from_at = c.from_at.through(b.name, file.string(), path);
    c.to_at = c.to_at.through(b.name, file.string(), path);
    connections_.push_back(std::move(c));
  }
  for (const auto& [name, ex] : inner.interface_inputs) {
    for (const auto& t : ex.targets) inputs_of_[b.name + "." + name].push_back(rename(t));
    if (!ex.default_source.empty())
      default_of_[b.name + "." + name] = {rename(ex.default_source),
                                          Origin(ex.path / "default").through(b.name, file.string(), path)};
  }
  for (const auto& [name, ex] : inner.interface_outputs) output_of_[b.name + "." + name] = rename(ex.targets.front());
  for (const auto& [name, ex] : inner.interface_params)
    for (const auto& t : ex.targets) param_of_[b.name + "." + name].push_back(rename(t));
  subsystem_path_[b.name] = path;
  {  // Remembered for drawings: this instance, then the ones inside it, renamed.
    SubsystemInstance inst{b.name, file.string(), {}, {}, b.origin, b.sampling};
    for (const auto& [name, ex] : inner.interface_inputs)
      for (const auto& t : ex.targets) inst.inputs[name].push_back(rename(t));
    for (const auto& [name, ex] : inner.interface_outputs) inst.outputs[name] = rename(ex.targets.front());
    spec.instances.push_back(std::move(inst));
    for (auto in : inner.instances) {
      in.name = pre + in.name;
      in.origin = in.origin.through(b.name, file.string(), path);
      for (auto& [n, ts] : in.inputs)
        for (auto& t : ts) t = rename(t);
      for (auto& [n, t] : in.outputs) t = rename(t);
      spec.instances.push_back(std::move(in));
    }
  }
}

void LevelFlattener::rewire_connections() {
  DiagramSpec& spec = spec_;
  Diagnostics& diags = diags_;
  // "exposes no input "yy" (exposed: y, yr, ...)": the names a subsystem exposes, from a map
  // keyed by "sub.port", with a suggestion for the one asked for.
  auto exposed = [](const auto& by_port, const std::string& sub, const std::string& asked) {
    std::vector<std::string> names;
    for (const auto& [key, v] : by_port)
      if (key.size() > sub.size() && key.compare(0, sub.size() + 1, sub + ".") == 0)
        names.push_back(key.substr(sub.size() + 1));
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    return did_you_mean(asked, names) + " (exposed: " + (list.empty() ? "none" : list) + ")";
  };
  // The outer connections, rewired through the exposed ports.
  for (const auto& c : spec.connections) {
    ConnectionSpec r = c;
    std::string bn, pn;
    if (split_port_ref(c.from, bn, pn) && subsystem_path_.count(bn)) {
      auto it = output_of_.find(c.from);
      if (it == output_of_.end()) {
        report(diags, c.from_at,
               "subsystem \"" + bn + "\" exposes no output \"" + pn + "\"" + exposed(output_of_, bn, pn));
        continue;
      }
      r.from = it->second;
    }
    if (split_port_ref(c.to, bn, pn) && subsystem_path_.count(bn)) {
      auto it = inputs_of_.find(c.to);
      if (it == inputs_of_.end()) {
        report(diags, c.to_at,
               "subsystem \"" + bn + "\" exposes no input \"" + pn + "\"" + exposed(inputs_of_, bn, pn));
        continue;
      }
      for (const auto& t : it->second) {
        ConnectionSpec rr = r;
        rr.to = t;
        connections_.push_back(rr);
      }
      fed_.insert(c.to);
      continue;
    }
    connections_.push_back(r);
  }
  // Exposed inputs with a default source that nothing outside feeds: the default feeds them.
  for (const auto& [name, ex] : spec.interface_inputs) fed_.insert(ex.targets.begin(), ex.targets.end());
  for (const auto& [port, d] : default_of_) {
    if (fed_.count(port)) continue;
    for (const auto& t : inputs_of_[port]) connections_.push_back({d.first, t, d.second, d.second});
  }
  for (auto& l : spec.log) {
    auto it = output_of_.find(l.signal);
    if (it != output_of_.end()) l.signal = it->second;
  }
}

void LevelFlattener::rewrite_interface() {
  DiagramSpec& spec = spec_;
  // This diagram's own interface, when it refers to a subsystem's exposed ports and
  // parameters, now refers to the inner ones (nesting of any depth).
  // Each target that stands for several inner ones is replaced by them.
  auto expand_targets = [](std::vector<std::string>& targets,
                           const std::map<std::string, std::vector<std::string>>& inner) {
    std::vector<std::string> t;
    for (const auto& target : targets) {
      auto it = inner.find(target);
      if (it == inner.end())
        t.push_back(target);
      else
        t.insert(t.end(), it->second.begin(), it->second.end());
    }
    targets = t;
  };
  for (auto& [name, ex] : spec.interface_inputs) {
    expand_targets(ex.targets, inputs_of_);
    if (auto it = output_of_.find(ex.default_source); it != output_of_.end()) ex.default_source = it->second;
  }
  for (auto& [name, ex] : spec.interface_outputs)
    if (auto it = output_of_.find(ex.targets.front()); it != output_of_.end()) ex.targets.front() = it->second;
  for (auto& [name, ex] : spec.interface_params) expand_targets(ex.targets, param_of_);
}

}  // namespace

}  // namespace blocksim
