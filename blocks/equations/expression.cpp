#include "blocks/equations/expression.hpp"

namespace blocksim::blocks {

namespace {
using nlohmann::json;
const json kStrings = {
    {"oneOf", json::array({{{"type", "string"}}, {{"type", "array"}, {"items", {{"type", "string"}}}}})}};
}  // namespace

void add_equation_params(ParamList<EquationBlock::Settings>& p, bool outputs_required) {
  using S = EquationBlock::Settings;
  ParamSpec inputs = ParamSpec::any(
      "inputs", json::object(), {{"type", "object"}, {"additionalProperties", {{"type", "integer"}, {"minimum", 1}}}},
      "input ports, {\"name\": size}; elements read as name[i] (and name when size 1)");
  if (outputs_required) inputs.example({{"u", 1}});  // what the example outputs read
  p.add(&S::inputs, std::move(inputs));
  p.add(&S::constants, ParamSpec::any("constants", json::object(),
                                      {{"type", "object"}, {"additionalProperties", {{"type", "number"}}}},
                                      "named numbers the expressions read, {\"name\": value}"));
  p.add(&S::definitions, ParamSpec::any("definitions", json::array(), kStrings,
                                        "intermediate results in order, \"name = expression\", each readable by the "
                                        "ones after it and by every expression"));
  const json outputs_schema = {{"type", "object"}, {"minProperties", 1}, {"additionalProperties", kStrings}};
  ParamSpec outputs =
      ParamSpec::any("outputs", outputs_required ? std::optional<json>{} : std::optional<json>{json()}, outputs_schema,
                     outputs_required ? "output ports, {\"name\": expression or [one per element]}"
                                      : "output ports, {\"name\": expression or [one per element]} "
                                        "(default: one port per state vector, the state as is)");
  if (outputs_required) outputs.example({{"y", "2 * u"}});
  p.add(&S::outputs, std::move(outputs));
  p.add(&S::jacobian,
        ParamSpec::any("jacobian", json(),
                       {{"type", "object"},
                        {"additionalProperties",
                         {{"type", "array"}, {"items", {{"type", "array"}, {"items", {{"type", "string"}}}}}}}},
                       "partial derivatives as expressions, one matrix (rows of expressions) per pair: "
                       "\"y'/y\" (the derivatives of state y by state y), \"y'/u\", \"out/y\", \"out/u\"; "
                       "\"0\" entries are structural zeros. Given, every pair the expressions read must be; "
                       "without it the engine differences the block"));
  p.add(&S::zero_crossings, ParamSpec::any("zero_crossings", json::array(), kStrings,
                                           "expressions whose sign changes are state events; mode[i] is the sign "
                                           "of the i-th, frozen between events"));
}

BlockType Expression::type() {
  ParamList<Settings> p;
  add_equation_params(p, true);
  return make_block_type<Expression>("expression", "outputs written as expressions of t and the inputs (muParser)",
                                     std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
