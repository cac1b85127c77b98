#include "framework/core/registry.hpp"

#include <stdexcept>

namespace blocksim {

void BlockRegistry::add(BlockType type) {
  if (type.name.empty()) throw std::invalid_argument("block type without a name");
  if (!type.make) throw std::invalid_argument("block type " + type.name + " has no factory");
  auto it = types_.find(type.name);
  if (it != types_.end())
    throw std::invalid_argument("block type \"" + type.name + "\" is already registered (by " + it->second.origin +
                                ")");
  std::string name = type.name;
  types_.emplace(std::move(name), std::move(type));
}

const char* to_string(BlockRole r) {
  switch (r) {
    case BlockRole::source:
      return "source";
    case BlockRole::operator_:
      return "operator";
    case BlockRole::plant:
      return "plant";
    case BlockRole::controller:
      return "controller";
    case BlockRole::estimator:
      return "estimator";
    case BlockRole::sink:
      return "sink";
    case BlockRole::other:
      break;
  }
  return "other";
}

const BlockType* BlockRegistry::find(const std::string& name) const {
  auto it = types_.find(name);
  return it == types_.end() ? nullptr : &it->second;
}

bool BlockRegistry::has_plugin(const std::string& canonical_path) const {
  for (const auto& p : plugins_)
    if (p == canonical_path) return true;
  return false;
}

std::vector<const BlockType*> BlockRegistry::types() const {
  std::vector<const BlockType*> out;
  for (const auto& [name, t] : types_) out.push_back(&t);
  return out;
}

BlockPtr BlockRegistry::create(const std::string& type, const nlohmann::json& params) const {
  const BlockType* t = find(type);
  if (!t) throw InputError("unknown block type \"" + type + "\"");
  Diagnostics d;
  auto p = Params::validate(t->params, params, "/params", d);
  if (!p) throw InputError(type, d);
  try {
    return BlockPtr(t->make(*p).release(), BlockDeleter{t->library});
  } catch (const ParamError& e) {
    d.error("/params/" + e.param(), e.what());
    throw InputError(type, d);
  }
}

}  // namespace blocksim
