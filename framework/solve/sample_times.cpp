#include "framework/solve/sample_times.hpp"

namespace blocksim {

std::string BlockRate::describe() const {
  switch (kind) {
    case discrete:
      return "discrete " + st.describe();
    case inherited:
      return "inherited " + st.describe();
    case constant:
      return "constant";
    default:
      return "continuous";
  }
}

std::vector<BlockRate> block_rates(const Wiring& w) {
  const std::size_t n = w.blocks.size();
  std::vector<BlockRate> rate(n);
  std::vector<char> state(n, 0);  // 0: not yet, 1: in progress, 2: done
  // Depth-first over the drivers of inheriting blocks (they have direct feedthrough, and
  // the wiring has no algebraic loop; a cycle met anyway is continuous).
  std::vector<std::pair<std::size_t, std::size_t>> stack;  // (block, next input)
  for (std::size_t root = 0; root < n; ++root) {
    if (state[root]) continue;
    stack.push_back({root, 0});
    state[root] = 1;
    while (!stack.empty()) {
      auto& [b, next] = stack.back();
      const Block& blk = *w.blocks[b];
      if (const auto* d = dynamic_cast<const DiscreteBlock*>(&blk)) {
        rate[b] = {BlockRate::discrete, d->sample_time()};
      } else if (blk.timing() == Block::Timing::constant) {
        rate[b] = {BlockRate::constant, {}};
      } else if (blk.timing() == Block::Timing::inherits) {
        if (next < w.sources[b].size()) {
          const PortId s = w.sources[b][next++];
          if (s.valid() && state[static_cast<std::size_t>(s.block)] == 0) {
            state[static_cast<std::size_t>(s.block)] = 1;
            stack.push_back({static_cast<std::size_t>(s.block), 0});
          }
          continue;
        }
        // Every driver done: constant unless some is sampled (all at one rate) or continuous.
        BlockRate r{BlockRate::constant, {}};
        for (const PortId& s : w.sources[b]) {
          if (!s.valid()) continue;
          const auto sb = static_cast<std::size_t>(s.block);
          const BlockRate& in = state[sb] == 2 ? rate[sb] : BlockRate{};  // in progress: a cycle
          if (in.kind == BlockRate::constant) continue;
          if (in.kind == BlockRate::continuous || (r.sampled() && !r.same_rate(in))) {
            r = {};
            break;
          }
          r = {BlockRate::inherited, in.st};
        }
        rate[b] = r;
      } else {
        rate[b] = {};
      }
      state[b] = 2;
      stack.pop_back();
    }
  }
  return rate;
}

}  // namespace blocksim
