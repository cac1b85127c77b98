#include "framework/block.hpp"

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
  if (xdot.size() != 0)
    throw std::logic_error("block declares states but does not compute their derivatives");
}

void Block::time_breakpoints(double, double, std::vector<double>&) const {}

void Block::calc_zero_crossings(const Context&, Eigen::Ref<Eigen::VectorXd> g) const {
  if (g.size() != 0)
    throw std::logic_error("block declares zero crossings but does not compute them");
}

bool Block::update_modes(const Context&, const int*, Eigen::Ref<Eigen::VectorXi>,
                         Eigen::Ref<Eigen::VectorXd>) const {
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

int Block::declare_output(std::string name, int size, Feedthrough feedthrough, std::string doc) {
  if (size <= 0) throw std::logic_error("output port " + name + " must have a positive size");
  if (find_output(name) >= 0) throw std::logic_error("output port " + name + " declared twice");
  std::vector<int> reads = feedthrough.is_all() ? all_inputs() : feedthrough.inputs();
  for (int i : reads)
    if (i < 0 || i >= num_inputs())
      throw std::logic_error("output port " + name + " reads an undeclared input");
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
