// BlockRegistry: block types by name. An object someone owns (the CLI, a test), filled
// explicitly -- by register_standard_blocks() for the built-in library and by plugins --
// never by static initialisers.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "framework/core/block.hpp"
#include "framework/core/param_list.hpp"
#include "framework/core/params.hpp"

namespace blocksim {

// What a block is for in a control loop: drawings colour blocks by it.
enum class BlockRole { other, source, operator_, plant, controller, estimator, sink };
const char* to_string(BlockRole r);

struct BlockType {
  // A plugin's library, kept loaded while the type lives. First, so that it is destroyed
  // last: `make` points into the library's code.
  std::shared_ptr<void> library;
  std::string name;
  std::string description;  // one line
  std::vector<ParamSpec> params;
  std::function<std::unique_ptr<Block>(const Params&)> make;
  std::string origin = "built-in";  // or the plugin's name and path
  BlockRole role = BlockRole::other;
};

class BlockRegistry {
 public:
  // Throws std::invalid_argument when the name is taken or the type is incomplete.
  void add(BlockType type);
  const BlockType* find(const std::string& name) const;
  std::vector<const BlockType*> types() const;  // sorted by name
  // Makes a block with checked parameters (throws InputError when they are bad). A block
  // of a plugin's type keeps the plugin loaded for as long as it lives.
  BlockPtr create(const std::string& type, const nlohmann::json& params = {}) const;

  // Plugin files already loaded (canonical paths): loading one twice is a no-op.
  bool has_plugin(const std::string& canonical_path) const;
  void note_plugin(const std::string& canonical_path) { plugins_.push_back(canonical_path); }
  const std::vector<std::string>& plugins() const { return plugins_; }

 private:
  std::map<std::string, BlockType> types_;
  std::vector<std::string> plugins_;
};

namespace detail {
// What every make_block_type below fills: the type's name, description, parameters and role,
// and how a block is made from checked parameters.
inline BlockType block_type(const std::string& name, const std::string& description, std::vector<ParamSpec> params,
                            BlockRole role, std::function<std::unique_ptr<Block>(const Params&)> make) {
  BlockType t;
  t.role = role;
  t.name = name;
  t.description = description;
  t.params = std::move(params);
  t.make = std::move(make);
  return t;
}
}  // namespace detail

// A BlockType for class B, constructed from its settings struct B::Settings, filled from
// the parameters declared (once each) in `params`.
template <class B>
BlockType make_block_type(const std::string& name, const std::string& description,
                          ParamList<typename B::Settings> params, BlockRole role = BlockRole::other) {
  std::vector<ParamSpec> specs = params.specs();
  return detail::block_type(
      name, description, std::move(specs), role, [list = std::move(params)](const Params& p) -> std::unique_ptr<Block> {
        const typename B::Settings s = list.fill(p);
        return list.naming_errors(s, [&] { return std::unique_ptr<Block>(std::make_unique<B>(s)); });
      });
}

// A BlockType for a block without parameters, default-constructed.
template <class B>
requires std::is_default_constructible_v<B> BlockType make_block_type(const std::string& name,
                                                                      const std::string& description,
                                                                      BlockRole role = BlockRole::other) {
  return detail::block_type(name, description, {}, role,
                            [](const Params&) -> std::unique_ptr<Block> { return std::make_unique<B>(); });
}

// The low-level form: B is constructed from the checked Params themselves and looks its
// parameters up by name (for blocks whose parameters are not fixed, e.g. generated ones).
// Prefer the ParamList form above: each parameter is then declared once.
template <class B>
BlockType make_block_type(const std::string& name, const std::string& description, const std::vector<ParamSpec>& params,
                          BlockRole role = BlockRole::other) {
  return detail::block_type(name, description, params, role,
                            [](const Params& p) -> std::unique_ptr<Block> { return std::make_unique<B>(p); });
}

}  // namespace blocksim
