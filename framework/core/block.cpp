#include "framework/core/block.hpp"

#include <algorithm>
#include <stdexcept>

namespace blocksim {

int Block::find_input(const std::string& name) const {
  for (std::size_t i = 0; i < inputs_.size(); ++i)
    if (inputs_[i].name == name) return static_cast<int>(i);
  return -1;
}

int Block::find_output(const std::string& name) const {
  for (std::size_t i = 0; i < outputs_.size(); ++i)
    if (outputs_[i].name == name) return static_cast<int>(i);
  return -1;
}

void Block::calc_derivatives(const Context&, Eigen::Ref<Eigen::VectorXd> xdot) const {
  if (xdot.size() != 0) throw std::logic_error("block declares states but does not compute their derivatives");
}

void Block::calc_jacobian(const Context&, const BlockJacobian&) const {
  throw std::logic_error("block says it has a Jacobian but does not compute it");
}

SparsityPattern diagonal_pattern(int n) {
  SparsityPattern p;
  p.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) p.emplace_back(i, i);
  return p;
}

JacobianLayout::JacobianLayout(const Block& b, bool use_sparsity)
    : nx(b.num_states()), ni(b.num_inputs()), no(b.num_outputs()) {
  parts.resize(static_cast<std::size_t>(1 + ni + no + no * ni));
  auto add = [&](const JacobianPart& which, int rows, int cols) {
    Part& q = parts[static_cast<std::size_t>(&part(which) - parts.data())];
    q.rows = rows;
    q.cols = cols;
    q.pattern = use_sparsity ? b.sparsity(which) : nullptr;
    q.offset = static_cast<int>(total);
    total += q.num_values();
  };
  add(JacobianPart::dxdot_dx(), nx, nx);
  for (int i = 0; i < ni; ++i) add(JacobianPart::dxdot_du(i), nx, b.input_port(i).size);
  for (int p = 0; p < no; ++p) add(JacobianPart::dy_dx(p), b.output_port(p).size, nx);
  for (int p = 0; p < no; ++p) {
    std::vector<int> reads = b.output_port(p).feedthrough;
    std::sort(reads.begin(), reads.end());
    reads.erase(std::unique(reads.begin(), reads.end()), reads.end());
    for (int i : reads) add(JacobianPart::dy_du(p, i), b.output_port(p).size, b.input_port(i).size);
  }
}

const JacobianLayout::Part& JacobianLayout::part(const JacobianPart& p) const {
  switch (p.kind) {
    case JacobianPart::kXX:
      return parts[0];
    case JacobianPart::kXU:
      return parts.at(static_cast<std::size_t>(1 + p.input));
    case JacobianPart::kYX:
      return parts.at(static_cast<std::size_t>(1 + ni + p.output));
    case JacobianPart::kYU:
      break;
  }
  if (p.output < 0 || p.output >= no || p.input < 0 || p.input >= ni)
    throw std::logic_error("JacobianLayout: no such part");
  return parts[static_cast<std::size_t>(1 + ni + no + p.output * ni + p.input)];
}

const SparsityPattern* Block::sparsity(const JacobianPart& p) const {
  for (const auto& [part, pattern] : sparsity_)
    if (part == p) return pattern.get();
  return nullptr;
}

void Block::declare_sparsity(const JacobianPart& part, SparsityPattern entries) {
  int rows = 0, cols = 0;
  auto in = [&](int i) { return input_port(i).size; };
  auto out = [&](int p) { return output_port(p).size; };
  switch (part.kind) {
    case JacobianPart::kXX:
      rows = cols = num_states();
      break;
    case JacobianPart::kXU:
      rows = num_states(), cols = in(part.input);
      break;
    case JacobianPart::kYX:
      rows = out(part.output), cols = num_states();
      break;
    case JacobianPart::kYU:
      rows = out(part.output), cols = in(part.input);
      break;
  }
  for (const auto& [r, c] : entries)
    if (r < 0 || r >= rows || c < 0 || c >= cols)
      throw std::logic_error("declare_sparsity: an entry outside the part (declare states and ports first)");
  for (auto& [p, pattern] : sparsity_)
    if (p == part) {
      *pattern = std::move(entries);
      return;
    }
  sparsity_.emplace_back(part, std::make_unique<SparsityPattern>(std::move(entries)));
}

void Block::time_breakpoints(double, double, std::vector<double>&) const {}
void Block::reset_history(const Context&) const {}
bool Block::record_history(const Context&, double) const { return false; }

void Block::sample_hits(double, double, std::vector<double>&) const {}

void Block::calc_zero_crossings(const Context&, Eigen::Ref<Eigen::VectorXd> g) const {
  if (g.size() != 0) throw std::logic_error("block declares zero crossings but does not compute them");
}

bool Block::update_modes(const Context&, const int*, Eigen::Ref<Eigen::VectorXi>, Eigen::Ref<Eigen::VectorXd>) const {
  return false;
}

int Block::declare_input(std::string name, int size, std::string doc, bool optional) {
  if (size <= 0) throw std::logic_error("input port " + name + " must have a positive size");
  if (find_input(name) >= 0) throw std::logic_error("input port " + name + " declared twice");
  inputs_.push_back({std::move(name), size, optional, std::move(doc)});
  const int index = num_inputs() - 1;
  // Outputs declared with the default feedthrough read every input, later ones included.
  for (std::size_t o = 0; o < outputs_.size(); ++o)
    if (feeds_all_[o]) outputs_[o].feedthrough.push_back(index);
  return index;
}

int Block::declare_output(std::string name, int size, std::string doc) {
  return declare_output(std::move(name), size, Feedthrough::all(), std::move(doc));
}

// NOLINTNEXTLINE(performance-unnecessary-value-param): the signature is the plugins' ABI.
int Block::declare_output(std::string name, int size, Feedthrough feedthrough, std::string doc) {
  if (size <= 0) throw std::logic_error("output port " + name + " must have a positive size");
  if (find_output(name) >= 0) throw std::logic_error("output port " + name + " declared twice");
  std::vector<int> reads = feedthrough.is_all() ? all_inputs() : feedthrough.inputs();
  for (int i : reads)
    if (i < 0 || i >= num_inputs()) throw std::logic_error("output port " + name + " reads an undeclared input");
  outputs_.push_back({std::move(name), size, std::move(reads), std::move(doc)});
  feeds_all_.push_back(feedthrough.is_all());
  return num_outputs() - 1;
}

std::vector<int> Block::all_inputs() const {
  std::vector<int> v;
  for (int i = 0; i < num_inputs(); ++i) v.push_back(i);
  return v;
}

}  // namespace blocksim
