#include "framework/solve/discrete_block.hpp"
#include "framework/loader/build_diagram.hpp"
#include "framework/loader/sampled_groups.hpp"
#include "framework/solve/sample_times.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "framework/core/params.hpp"

namespace blocksim {

namespace {

// A diagram built in phases: the blocks made from their specs, the connections wired, the
// rates, the interface and the inputs checked, the algebraic loops found, the logged
// signals resolved. Every phase reports what it finds and goes on, so that one check
// lists every problem.
class DiagramBuilder {
 public:
  DiagramBuilder(const DiagramSpec& spec, const BlockRegistry& registry, Diagnostics& diags, StopToken stop)
      : spec_(spec), registry_(registry), diags_(diags), stop_(stop) {}

  std::unique_ptr<CompiledDiagram> build(Wiring* keep) {
    const std::size_t before = diags_.size();
    for (std::size_t i = 0; i < spec_.blocks.size(); ++i) {
      throw_if_stopped(stop_, "making the diagram's blocks");
      make_block(i);
    }
    throw_if_stopped(stop_, "wiring the diagram");
    connect();
    check_rate_transitions();
    if (spec_.as_subsystem) {  // a subsystem file on its own: what its interface names must exist
      PortId p;
      for (const auto& [ref, at] : spec_.free_inputs) resolve(ref, false, at, p);
      for (const auto& [name, ex] : spec_.interface_outputs) resolve(ex.targets.front(), true, Origin(ex.path), p);
    }
    check_inputs_connected();
    check_algebraic_loops();
    resolve_logs();
    Wiring& w = w_;
    Diagnostics& diags = diags_;
    const DiagramSpec& spec = spec_;
    if (keep) {
      *keep = std::move(w);
      return nullptr;
    }
    if (diags.size() != before || incomplete_) return nullptr;
    if (w.blocks.empty() && diags.empty()) {
      diags.error("/blocks", "the diagram has no blocks");
      return nullptr;
    }
    if (!group_sampled_subsystems(spec, w, logs_, diags)) return nullptr;
    throw_if_stopped(stop_, "scheduling the diagram");
    return std::make_unique<CompiledDiagram>(spec.name, std::move(w), logs_, every_);
  }

 private:
  // Makes block i of the spec (its parameters validated) and adds it to the wiring, or
  // reports why it cannot be made and remembers its name as invalid.
  void make_block(std::size_t i);
  // Resolves "block.port"; false (with a diagnostic unless the block itself was bad).
  bool resolve(const std::string& ref, bool output, const Origin& path, PortId& out);
  void connect();
  // Between two discrete rates the data goes through a hold at the reader's rate, said
  // explicitly (Simulink asks for a rate transition there); inherited rates (a gain
  // between two discrete blocks) are seen through.
  void check_rate_transitions();
  void check_inputs_connected();
  void check_algebraic_loops();
  void resolve_logs();

  struct Connected {
    std::string from, to;
    Origin to_at;
  };
  const DiagramSpec& spec_;
  const BlockRegistry& registry_;
  Diagnostics& diags_;
  const StopToken stop_;
  Wiring w_;
  std::map<std::string, int> index_;            // name -> block index in w_
  std::map<std::string, std::string> invalid_;  // names of blocks that could not be made
  std::map<std::string, std::size_t> first_seen_;
  std::vector<std::string> excused_;  // inputs whose source was already reported (not "unconnected")
  std::map<std::pair<int, int>, Connected> connected_at_;  // input -> the connection driving it
  bool incomplete_ = false;
  std::vector<PortId> logs_;
  std::vector<int> every_;
};

void DiagramBuilder::make_block(std::size_t i) {
  const DiagramSpec& spec = spec_;
  Diagnostics& diags = diags_;
  Wiring& w = w_;
  auto& invalid = invalid_;
  const BlockSpec& b = spec.blocks[i];
  const Origin& at = b.origin;
  if (!b.name.empty()) {
    auto [it, fresh] = first_seen_.emplace(b.name, i);
    if (!fresh) {
      report(
          diags, at / "name",
          "duplicate block name \"" + b.name + "\" (first used at " + spec.blocks[it->second].origin.describe() + ")");
      return;
    }
  }
  if (!b.valid) {
    if (!b.name.empty()) invalid[b.name] = b.type;
    return;
  }
  if (!b.subsystem.empty()) {  // a subsystem that could not be flattened (reported there)
    invalid[b.name] = b.type;
    return;
  }
  const BlockType* type = registry_.find(b.type);
  if (!type) {
    std::vector<std::string> names;
    for (const auto* t : registry_.types()) names.push_back(t->name);
    report(diags, at / "type",
           "unknown block type \"" + b.type + "\"" + did_you_mean(b.type, names) +
               " (`blocksim blocks` lists the known types)");
    invalid[b.name] = b.type;
    return;
  }
  Diagnostics pd;
  auto params = Params::validate(type->params, b.params, (at.path / "params").str(), pd);
  for (const auto& item : pd.items()) {
    Origin o = at;
    o.path = JsonPath::raw(item.path);
    report(diags, o, item.message);
  }
  if (!params) {
    invalid[b.name] = b.type;
    return;
  }
  try {
    BlockPtr blk(type->make(*params).release(), BlockDeleter{type->library});
    // A sample time far below the run's span: refused here, at the parameter, as `run`
    // would refuse it at the first segment (DiscreteBlock::kMaxHits).
    if (const auto* d = dynamic_cast<const DiscreteBlock*>(blk.get()); d && d->sample_time().period > 0) {
      const double hits = (spec.simulation.t_final - spec.simulation.t_start) / d->sample_time().period;
      if (hits > static_cast<double>(DiscreteBlock::kMaxHits))
        report(diags, at / "params" / "sample_time",
               "block \"" + b.name + "\": a sample time of " + fmt_number(d->sample_time().period) + " s gives " +
                   fmt_number(std::floor(hits)) + " sample hits between t = " + fmt_number(spec.simulation.t_start) +
                   " and " + fmt_number(spec.simulation.t_final) + " (at most " +
                   std::to_string(DiscreteBlock::kMaxHits) + "; each is an integrator restart)");
    }
    index_[b.name] = static_cast<int>(w.blocks.size());
    w.names.push_back(b.name);
    w.types.push_back(b.type);
    w.sources.emplace_back(static_cast<std::size_t>(blk->num_inputs()));
    w.blocks.push_back(std::move(blk));
  } catch (const ParamError& e) {
    // e.param() may name a member inside a parameter ("model/m2"): a relative pointer.
    Origin o = at / "params";
    o.path = JsonPath::raw(o.path.str() + "/" + e.param());
    report(diags, o, "block \"" + b.name + "\": " + e.what());
    invalid[b.name] = b.type;
  } catch (const std::exception& e) {
    report(diags, at, "block \"" + b.name + "\" (" + b.type + ") cannot be made: " + e.what());
    invalid[b.name] = b.type;
  } catch (...) {  // a plugin may throw anything
    report(diags, at,
           "block \"" + b.name + "\" (" + b.type +
               ") cannot be made: its constructor threw a "
               "non-standard exception (" +
               type->origin + ")");
    invalid[b.name] = b.type;
  }
}

std::string port_list(const Block& blk, bool outputs) {
  std::string s;
  const int n = outputs ? blk.num_outputs() : blk.num_inputs();
  for (int i = 0; i < n; ++i)
    s += (s.empty() ? "" : ", ") + (outputs ? blk.output_port(i).name : blk.input_port(i).name);
  return s.empty() ? std::string("none") : s;
}

bool DiagramBuilder::resolve(const std::string& ref, bool output, const Origin& path, PortId& out) {
  Diagnostics& diags = diags_;
  const Wiring& w = w_;
  std::string bn, pn;
  if (!split_port_ref(ref, bn, pn)) {
    report(diags, path, "\"" + ref + "\" is not of the form \"block.port\"");
    return false;
  }
  auto it = index_.find(bn);
  if (it == index_.end()) {
    if (!invalid_.count(bn)) report(diags, path, "no block named \"" + bn + "\" (in \"" + ref + "\")");
    return false;
  }
  const Block& blk = *w.blocks[static_cast<std::size_t>(it->second)];
  const int p = output ? blk.find_output(pn) : blk.find_input(pn);
  if (p < 0) {
    const std::string& type = w.types[static_cast<std::size_t>(it->second)];
    report(diags, path,
           "block \"" + bn + "\" (" + type + ") has no " + (output ? "output" : "input") + " port \"" + pn + "\" (" +
               (output ? "outputs: " : "inputs: ") + port_list(blk, output) + ")");
    return false;
  }
  out = {it->second, p};
  return true;
}

void DiagramBuilder::connect() {
  const DiagramSpec& spec = spec_;
  Diagnostics& diags = diags_;
  Wiring& w = w_;
  std::map<std::pair<int, int>, std::string> driven_by;  // input -> "from (path)"
  // A connection with several targets is one connection per target, all with the same
  // "from": a bad one is said once.
  std::set<std::pair<std::string, std::string>> bad_from;
  for (const auto& c : spec.connections) {
    PortId src, dst;
    const auto from_key = std::make_pair(c.from_at.describe(), c.from);
    const bool ok_src = !bad_from.count(from_key) && resolve(c.from, true, c.from_at, src);
    if (!ok_src) bad_from.insert(from_key);
    const bool ok_dst = resolve(c.to, false, c.to_at, dst);
    if (!ok_src) excused_.push_back(c.to);
    if (!ok_src || !ok_dst) continue;
    const auto& in = w.blocks[static_cast<std::size_t>(dst.block)]->input_port(dst.port);
    const auto& outp = w.blocks[static_cast<std::size_t>(src.block)]->output_port(src.port);
    if (in.size != outp.size) {
      report(diags, c.to_at,
             "size mismatch: " + c.from + " has " + std::to_string(outp.size) + " element(s), " + c.to + " expects " +
                 std::to_string(in.size));
      excused_.push_back(c.to);  // reported here, not again as "not connected"
      continue;
    }
    auto [it, fresh] =
        driven_by.emplace(std::make_pair(dst.block, dst.port), c.from + " (" + c.from_at.describe() + ")");
    if (!fresh) {
      report(diags, c.to_at,
             "input " + c.to + " is driven twice: by " + it->second + " and by " + c.from + " (" +
                 c.from_at.describe() + ")");
      continue;
    }
    w.sources[static_cast<std::size_t>(dst.block)][static_cast<std::size_t>(dst.port)] = src;
    connected_at_[{dst.block, dst.port}] = {c.from, c.to, c.to_at};
  }
}

void DiagramBuilder::check_rate_transitions() {
  Diagnostics& diags = diags_;
  const Wiring& w = w_;
  const std::vector<BlockRate> rates = block_rates(w);
  for (const auto& [dst, c] : connected_at_) {
    const auto* to_d = dynamic_cast<const DiscreteBlock*>(w.blocks[static_cast<std::size_t>(dst.first)].get());
    if (!to_d || to_d->is_rate_transition()) continue;
    const PortId src = w.sources[static_cast<std::size_t>(dst.first)][static_cast<std::size_t>(dst.second)];
    const BlockRate& from = rates[static_cast<std::size_t>(src.block)];
    const BlockRate& to = rates[static_cast<std::size_t>(dst.first)];
    if (from.sampled() && !from.same_rate(to))
      report(diags, c.to_at,
             c.to + " (" + to.describe() + ") reads " + c.from + " (" + from.describe() +
                 ") at another rate: put a zero_order_hold with sample_time " + to.st.describe() +
                 " between them (the rate transition)");
  }
}

void DiagramBuilder::check_inputs_connected() {
  const DiagramSpec& spec = spec_;
  Diagnostics& diags = diags_;
  const Wiring& w = w_;
  // An unconnected inner input that a subsystem instance exposes is the instance's
  // unconnected input: said once, by its exposed name, where the instance is written.
  auto exposed_by = [&](const std::string& ref) -> std::pair<const SubsystemInstance*, std::string> {
    for (const auto& inst : spec.instances)  // outermost first
      for (const auto& [name, targets] : inst.inputs)
        if (std::find(targets.begin(), targets.end(), ref) != targets.end()) return {&inst, name};
    return {nullptr, {}};
  };
  std::set<std::string> said;  // exposed inputs reported
  for (std::size_t b = 0; b < w.blocks.size(); ++b) {
    const Block& blk = *w.blocks[b];
    for (int i = 0; i < blk.num_inputs(); ++i) {
      if (w.sources[b][static_cast<std::size_t>(i)].valid() || blk.input_port(i).optional) continue;
      const std::string ref = w.names[b] + "." + blk.input_port(i).name;
      if (std::find(excused_.begin(), excused_.end(), ref) != excused_.end()) {
        incomplete_ = true;  // its source is reported elsewhere; the diagram cannot be built
        continue;
      }
      if (spec.free_inputs.count(ref)) {  // a subsystem file checked on its own: fed by its user
        incomplete_ = true;
        continue;
      }
      const std::string size = std::to_string(blk.input_port(i).size) + " element(s)";
      if (auto [inst, name] = exposed_by(ref); inst) {
        if (!said.insert(inst->name + "." + name).second) continue;
        std::string feeds;
        for (const auto& t : inst->inputs.at(name)) feeds += (feeds.empty() ? "" : ", ") + t;
        report(diags, inst->origin,
               "input " + inst->name + "." + name + " of subsystem \"" + inst->name + "\" (" + size +
                   ") is not connected (it feeds " + feeds + ")");
        continue;
      }
      const std::size_t spec_index = first_seen_[w.names[b]];
      report(diags, spec.blocks[spec_index].origin, "input " + ref + " (" + size + ") is not connected");
    }
  }
}

void DiagramBuilder::check_algebraic_loops() {
  Diagnostics& diags = diags_;
  const Wiring& w = w_;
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
}

void DiagramBuilder::resolve_logs() {
  const DiagramSpec& spec = spec_;
  for (const auto& l : spec.log) {
    PortId p;
    if (resolve(l.signal, true, l.at, p)) {
      logs_.push_back(p);
      every_.push_back(l.every > 0 ? l.every : spec.log_every);
    }
  }
  if (spec.log.empty()) every_.push_back(spec.log_every);
}

}  // namespace

std::unique_ptr<CompiledDiagram> build_diagram(const DiagramSpec& spec, const BlockRegistry& registry,
                                               Diagnostics& diags, Wiring* keep, StopToken stop) {
  return DiagramBuilder(spec, registry, diags, stop).build(keep);
}

}  // namespace blocksim
