#include "blocks/equations/ode.hpp"

#include "blocks/equations/expression.hpp"

namespace blocksim::blocks {

BlockType Ode::type() {
  using nlohmann::json;
  ParamList<Settings> p;
  p.add(&Settings::states,
        ParamSpec::any(
            "states", std::nullopt,
            {{"type", "object"},
             {"minProperties", 1},
             {"additionalProperties",
              {{"oneOf", json::array({{{"type", "number"}},
                                      {{"type", "array"}, {"minItems", 1}, {"items", {{"type", "number"}}}}})}}}},
            "continuous states with their initial values, {\"y\": [1, 0, 0]}")
            .example({{"x", 1.0}}));
  p.add(&Settings::derivatives,
        ParamSpec::any("derivatives", std::nullopt,
                       {{"oneOf", json::array({{{"type", "string"}},
                                               {{"type", "array"}, {"items", {{"type", "string"}}}},
                                               {{"type", "object"}}})}},
                       "the states' derivatives: a list (one state vector) or {\"state\": [expressions]}")
            .example(json::array({"-x"})));
  add_equation_params(p, false);
  return make_block_type<Ode>("ode", "continuous states with derivatives written as expressions (muParser)",
                              std::move(p), BlockRole::plant);
}

}  // namespace blocksim::blocks
