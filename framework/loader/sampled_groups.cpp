#include "framework/loader/sampled_groups.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "framework/core/params.hpp"
#include "framework/solve/sampled_subsystem.hpp"

namespace blocksim {

namespace {

struct Group {
  const SubsystemInstance* inst = nullptr;
  SampleTime st;
  SampledSubsystem::Method method = SampledSubsystem::Method::rk4;
  int substeps = 1;
  std::vector<int> members;                      // flat block indices, in order
  std::vector<PortId> held;                      // inner ports read outside, in order
  std::map<std::pair<int, int>, int> held_port;  // flat (block, port) -> output port
  std::vector<PortId> derived;                   // logged inner ports
  std::map<std::pair<int, int>, int> derived_port;
  int index = -1;  // in the new wiring
};

// The sampling of one instance, or false with the reasons.
bool read_sampling(const SubsystemInstance& inst, Group& g, Diagnostics& diags) {
  const nlohmann::json& s = inst.sampling;
  bool ok = true;
  auto bad = [&](const char* key, const std::string& message) {
    report(diags, inst.origin / key, "subsystem \"" + inst.name + "\": " + message);
    ok = false;
  };
  auto ts = s.find("sample_time");
  if (ts == s.end()) {
    bad(s.contains("method") ? "method" : "substeps",
        "\"method\" and \"substeps\" belong to a sampled subsystem: give its \"sample_time\" too");
    return false;
  }
  std::vector<double> v;
  if (ts->is_number())
    v.push_back(ts->get<double>());
  else if (ts->is_array() && !ts->empty() && ts->size() <= 2 &&
           std::all_of(ts->begin(), ts->end(), [](const auto& e) { return e.is_number(); }))
    for (const auto& e : *ts) v.push_back(e.get<double>());
  else {
    bad("sample_time", "sample_time must be Ts or [Ts, offset] (numbers, in s), got " + ts->dump());
    return false;
  }
  try {  // the checks of a discrete block's sample_time parameter
    g.st = sample_time_of(Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
  } catch (const ParamError& e) {
    bad("sample_time", std::string("sample_time: the ") + e.what());
  }
  if (auto m = s.find("method"); m != s.end()) {
    if (!m->is_string() || !SampledSubsystem::parse_method(m->get<std::string>(), g.method))
      bad("method",
          "method must be \"euler\", \"rk4\" or \"exact\" (how the inner states advance over a period), got " +
              m->dump());
  }
  if (auto n = s.find("substeps"); n != s.end()) {
    if (!n->is_number_integer() || n->get<long long>() < 1 || n->get<long long>() > 1000000)
      bad("substeps",
          "substeps must be a whole number from 1 to 1e6 (steps of Ts / substeps per period), got " + n->dump());
    else
      g.substeps = static_cast<int>(n->get<long long>());
  }
  return ok;
}

std::string ref_of(const Wiring& w, PortId p) {
  return w.names[static_cast<std::size_t>(p.block)] + "." +
         w.blocks[static_cast<std::size_t>(p.block)]->output_port(p.port).name;
}

}  // namespace

namespace {

// The sampled subsystems of a flat wiring made into SampledSubsystem blocks: the groups
// read and checked, the blocks renumbered (a group takes the place of its first member),
// each group's inner diagram compiled, the outer wiring and the logged ports remapped.
class SampledGrouping {
 public:
  SampledGrouping(const DiagramSpec& spec, Wiring& w, std::vector<PortId>& logs, Diagnostics& diags)
      : spec_(spec), w_(w), logs_(logs), diags_(diags), nb_(static_cast<int>(w.blocks.size())) {}

  bool run() {
    bool ok = read_groups();
    if (groups_.empty()) return true;
    if (!ok || !assign_members()) return false;
    renumber();
    find_held_and_derived();
    Wiring out;
    outer_wiring(out);
    for (auto& g : groups_) make_group_block(g, out);
    remap_logs(out);
    w_ = std::move(out);
    return true;
  }

 private:
  bool read_groups();
  // Which group each flat block belongs to; a sampled subsystem holds continuous blocks.
  bool assign_members();
  // New indices: outer blocks keep their order, a group takes the place of its first member.
  void renumber();
  // The inner ports read from outside their group are its held outputs; the logged ones
  // are its derived outputs.
  void find_held_and_derived();
  // A source as the new wiring sees it from outside its group.
  PortId outside(PortId s) const {
    const int gs = group_of_[static_cast<std::size_t>(s.block)];
    if (gs < 0) return {new_index_[static_cast<std::size_t>(s.block)], s.port};
    const Group& g = groups_[static_cast<std::size_t>(gs)];
    return {g.index, g.held_port.at({s.block, s.port})};
  }
  void outer_wiring(Wiring& out);
  // The group's inner diagram (its members and an inport per input fed from outside),
  // compiled into one SampledSubsystem block at the group's place in `out`.
  void make_group_block(Group& g, Wiring& out);
  void remap_logs(const Wiring& out);

  const DiagramSpec& spec_;
  Wiring& w_;
  std::vector<PortId>& logs_;
  Diagnostics& diags_;
  const int nb_;
  std::vector<Group> groups_;
  std::vector<int> group_of_;   // flat block -> group (-1: none)
  std::vector<int> new_index_;  // flat block outside the groups -> its index in the new wiring
  int next_ = 0;
};

bool SampledGrouping::read_groups() {
  const DiagramSpec& spec = spec_;
  Diagnostics& diags = diags_;
  bool ok = true;
  for (const auto& inst : spec.instances) {
    if (inst.sampling.is_null()) continue;
    for (const auto& g : groups_)
      if (inst.name.compare(0, g.inst->name.size() + 1, g.inst->name + "/") == 0) {
        report(diags, inst.origin,
               "subsystem \"" + inst.name + "\" is sampled inside the sampled subsystem \"" + g.inst->name +
                   "\": a sampled subsystem holds continuous blocks only");
        ok = false;
      }
    Group g;
    g.inst = &inst;
    ok = read_sampling(inst, g, diags) && ok;
    groups_.push_back(std::move(g));
  }
  return ok;
}

bool SampledGrouping::assign_members() {
  const Wiring& w = w_;
  Diagnostics& diags = diags_;
  bool ok = true;
  group_of_.assign(static_cast<std::size_t>(nb_), -1);
  for (int b = 0; b < nb_; ++b)
    for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
      const std::string& name = groups_[gi].inst->name;
      if (w.names[static_cast<std::size_t>(b)].compare(0, name.size() + 1, name + "/") == 0) {
        group_of_[static_cast<std::size_t>(b)] = static_cast<int>(gi);
        groups_[gi].members.push_back(b);
      }
    }
  for (auto& g : groups_) {
    for (int b : g.members)
      if (dynamic_cast<const DiscreteBlock*>(w.blocks[static_cast<std::size_t>(b)].get())) {
        report(
            diags, g.inst->origin / "sample_time",
            "subsystem \"" + g.inst->name + "\" is sampled, and its block \"" + w.names[static_cast<std::size_t>(b)] +
                "\" (" + w.types[static_cast<std::size_t>(b)] +
                ") is discrete: a sampled subsystem holds continuous blocks (the subsystem's sample time is theirs)");
        ok = false;
      }
    if (g.members.empty()) {
      report(diags, g.inst->origin, "subsystem \"" + g.inst->name + "\" is sampled but has no blocks");
      ok = false;
    }
  }
  return ok;
}

void SampledGrouping::renumber() {
  new_index_.assign(static_cast<std::size_t>(nb_), -1);
  for (int b = 0; b < nb_; ++b) {
    const int gi = group_of_[static_cast<std::size_t>(b)];
    if (gi < 0)
      new_index_[static_cast<std::size_t>(b)] = next_++;
    else if (groups_[static_cast<std::size_t>(gi)].index < 0)
      groups_[static_cast<std::size_t>(gi)].index = next_++;
  }
}

void SampledGrouping::find_held_and_derived() {
  const Wiring& w = w_;
  for (int b = 0; b < nb_; ++b)
    for (const PortId& s : w.sources[static_cast<std::size_t>(b)]) {
      if (!s.valid()) continue;
      const int gs = group_of_[static_cast<std::size_t>(s.block)];
      if (gs < 0 || gs == group_of_[static_cast<std::size_t>(b)]) continue;
      Group& g = groups_[static_cast<std::size_t>(gs)];
      if (g.held_port.emplace(std::make_pair(s.block, s.port), static_cast<int>(g.held.size())).second)
        g.held.push_back(s);
    }
  for (const PortId& p : logs_) {
    const int gi = group_of_[static_cast<std::size_t>(p.block)];
    if (gi < 0) continue;
    Group& g = groups_[static_cast<std::size_t>(gi)];
    if (g.derived_port.emplace(std::make_pair(p.block, p.port), static_cast<int>(g.derived.size())).second)
      g.derived.push_back(p);
  }
}

void SampledGrouping::outer_wiring(Wiring& out) {
  Wiring& w = w_;
  out.names.resize(static_cast<std::size_t>(next_));
  out.types.resize(static_cast<std::size_t>(next_));
  out.blocks.resize(static_cast<std::size_t>(next_));
  out.sources.resize(static_cast<std::size_t>(next_));
  for (int b = 0; b < nb_; ++b) {
    if (group_of_[static_cast<std::size_t>(b)] >= 0) continue;
    const auto nbi = static_cast<std::size_t>(new_index_[static_cast<std::size_t>(b)]);
    out.names[nbi] = w.names[static_cast<std::size_t>(b)];
    out.types[nbi] = w.types[static_cast<std::size_t>(b)];
    for (const PortId& s : w.sources[static_cast<std::size_t>(b)])
      out.sources[nbi].push_back(s.valid() ? outside(s) : s);
    out.blocks[nbi] = std::move(w.blocks[static_cast<std::size_t>(b)]);
  }
}

void SampledGrouping::make_group_block(Group& g, Wiring& out) {
  Wiring& w = w_;
  const SubsystemInstance& inst = *g.inst;
  Wiring inner;
  std::map<int, int> inner_index;
  for (int b : g.members) {
    inner_index[b] = static_cast<int>(inner.names.size());
    inner.names.push_back(w.names[static_cast<std::size_t>(b)]);
    inner.types.push_back(w.types[static_cast<std::size_t>(b)]);
    inner.sources.emplace_back();
  }
  // The subsystem's inputs: one per exposed input fed from outside (an inport inside).
  std::vector<SampledSubsystem::Input> inputs;
  std::vector<PortId> input_sources;     // outer, per input
  std::map<std::string, int> inport_of;  // exposed name -> inner inport block
  auto exposed_input = [&](const std::string& ref) {
    for (const auto& [name, targets] : inst.inputs)
      if (std::find(targets.begin(), targets.end(), ref) != targets.end()) return name;
    return "in" + std::to_string(inputs.size());
  };
  for (int b : g.members) {
    const auto bb = static_cast<std::size_t>(b);
    for (std::size_t i = 0; i < w.sources[bb].size(); ++i) {
      const PortId s = w.sources[bb][i];
      if (!s.valid()) {
        inner.sources[static_cast<std::size_t>(inner_index[b])].push_back(s);
        continue;
      }
      if (group_of_[static_cast<std::size_t>(s.block)] == group_of_[bb]) {
        inner.sources[static_cast<std::size_t>(inner_index[b])].push_back({inner_index[s.block], s.port});
        continue;
      }
      const std::string name = exposed_input(w.names[bb] + "." + w.blocks[bb]->input_port(static_cast<int>(i)).name);
      auto it = inport_of.find(name);
      if (it == inport_of.end()) {
        const int size = w.blocks[bb]->input_port(static_cast<int>(i)).size;
        it = inport_of.emplace(name, static_cast<int>(g.members.size() + inputs.size())).first;  // after the members
        inputs.push_back({name, size, 0});
        input_sources.push_back(outside(s));
      }
      inner.sources[static_cast<std::size_t>(inner_index[b])].push_back({it->second, 0});
    }
  }
  // Output names: the exposed output that is the port, else the inner port's own name.
  std::vector<SampledSubsystem::Output> held, derived;
  for (const PortId& p : g.held) {
    std::string name;
    for (const auto& [n, ref] : inst.outputs)
      if (ref == ref_of(w, p) && name.empty()) name = n;
    if (name.empty()) name = "out" + std::to_string(held.size());
    held.push_back({name, {inner_index[p.block], p.port}});
  }
  const std::string prefix = inst.name + "/";
  for (const PortId& p : g.derived)
    derived.push_back({ref_of(w, p).substr(prefix.size()), {inner_index[p.block], p.port}});
  for (int b : g.members) inner.blocks.push_back(std::move(w.blocks[static_cast<std::size_t>(b)]));
  for (const auto& in : inputs) {
    inner.names.push_back(inst.name + "/input " + in.name);
    inner.types.push_back("inport");
    inner.sources.emplace_back();
    inner.blocks.push_back(SampledSubsystem::make_inport(in.size));
  }
  const int n_members = static_cast<int>(g.members.size());
  auto compiled = std::make_unique<CompiledDiagram>(inst.name, std::move(inner), std::vector<PortId>{});
  for (std::size_t i = 0; i < inputs.size(); ++i)
    inputs[i].state_offset = compiled->state_offset(n_members + static_cast<int>(i));
  const auto gi = static_cast<std::size_t>(g.index);
  out.names[gi] = inst.name;
  out.types[gi] = "sampled_subsystem";
  out.sources[gi] = input_sources;
  out.blocks[gi] = BlockPtr(new SampledSubsystem(g.st, g.method, g.substeps, std::move(compiled), std::move(inputs),
                                                 std::move(held), std::move(derived)));
}

void SampledGrouping::remap_logs(const Wiring& out) {
  for (PortId& p : logs_) {
    const int gi = group_of_[static_cast<std::size_t>(p.block)];
    if (gi < 0) {
      p = {new_index_[static_cast<std::size_t>(p.block)], p.port};
      continue;
    }
    const Group& g = groups_[static_cast<std::size_t>(gi)];
    const Block& blk = *out.blocks[static_cast<std::size_t>(g.index)];
    p = {g.index, blk.num_outputs() - static_cast<int>(g.derived.size()) + g.derived_port.at({p.block, p.port})};
  }
}

}  // namespace

bool group_sampled_subsystems(const DiagramSpec& spec, Wiring& w, std::vector<PortId>& logs, Diagnostics& diags) {
  return SampledGrouping(spec, w, logs, diags).run();
}

}  // namespace blocksim
