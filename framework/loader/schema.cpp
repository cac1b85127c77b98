#include "framework/loader/schema.hpp"

#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/settings.hpp"

namespace blocksim {

using nlohmann::json;

namespace {

// Bounds of a number (or of every element of a vector / matrix).
json number_schema(const ParamSpec& p, const char* type = "number") {
  json s = {{"type", type}};
  if (p.min) s[p.min_exclusive ? "exclusiveMinimum" : "minimum"] = *p.min;
  if (p.max) s[p.max_exclusive ? "exclusiveMaximum" : "maximum"] = *p.max;
  return s;
}

const char* kName = "^[A-Za-z0-9_-]{1,200}$";
const char* kPortRef = "^[^.]+(\\.[^.]+)*\\.[^.]+$";  // block.port (block may hold '/')

json string_or_strings(const json& item) {
  return {{"oneOf", json::array({item, {{"type", "array"}, {"minItems", 1}, {"items", item}}})}};
}

json simulation_schema() {
  auto doc = [](json schema, const char* text) {
    schema["description"] = text;
    return schema;
  };
  const json positive = {{"type", "number"}, {"exclusiveMinimum", 0}};
  const json nonnegative = {{"type", "number"}, {"minimum", 0}};
  json methods = json::array();
  for (const char* m : kSolverMethods) methods.push_back(m);
  return {
      {"type", "object"},
      {"description", "solver and time span; command-line options override these"},
      {"additionalProperties", false},
      {"properties",
       {{"t_start", {{"type", "number"}, {"description", "start time [s]"}}},
        {"t_final", {{"type", "number"}, {"description", "end time [s]"}}},
        {"output_interval", doc(nonnegative, "output grid [s]")},
        {"solver", {{"enum", methods}, {"description", "integration method"}}},
        {"rtol", doc(positive, "relative tolerance (bdf, adams)")},
        {"atol", doc(positive, "absolute tolerance (bdf, adams)")},
        {"max_step", doc(nonnegative, "largest step, 0 = unlimited")},
        {"initial_step", doc(nonnegative, "first step, 0 = solver's choice")},
        {"max_steps",
         {{"type", "integer"},
          {"minimum", 1},
          {"description",
           "internal steps allowed in the whole run (bdf, adams); default 1e5 per simulated second, at least 5e5, at "
           "most 2e7"}}},
        {"dt", doc(positive, "step of rk4 and euler [s]")},
        {"jacobian",
         {{"enum", {"analytic", "dq"}},
          {"description",
           "bdf's Jacobian: assembled from the blocks' partial derivatives, or CVODE's differences over the whole "
           "system"}}},
        {"linear_solver",
         {{"enum", {"auto", "dense", "klu"}},
          {"description", "bdf's linear solver: dense, sparse KLU, or chosen by size and density"}}},
        {"table",
         {{"type", "string"},
          {"description",
           "ARKODE Butcher table of the dirk or erk solver (e.g. ESDIRK436L2SA_6_3_4, KVAERNO_4_2_3, "
           "DORMAND_PRINCE_7_4_5, VERNER_8_5_6)"}}},
        {"max_order",
         {{"type", "integer"},
          {"minimum", 0},
          {"maximum", 12},
          {"description", "largest order of bdf (1-5) or adams (1-12); 0 = the solver's (5, 12)"}}},
        {"stability_limit_detection",
         {{"type", "boolean"},
          {"description",
           "bdf: CVODE's stability-limit detection (lowers the order when the step is at a stability boundary)"}}},
        {"max_nonlinear_iters",
         {{"type", "integer"},
          {"minimum", 0},
          {"description", "bdf, adams, dirk: nonlinear iterations per solve; 0 = the solver's (3)"}}},
        {"nonlinear_conv_coef",
         doc(nonnegative, "bdf, adams, dirk: safety factor of the nonlinear convergence test; 0 = the solver's (0.1)")},
        {"max_error_test_fails",
         {{"type", "integer"},
          {"minimum", 0},
          {"description", "error test failures allowed per step; 0 = the solver's (7)"}}},
        {"predictor",
         {{"type", "integer"},
          {"minimum", 0},
          {"maximum", 3},
          {"description", "dirk: ARKODE's predictor (0 trivial, 1 maximum order, 2 variable order, 3 cutoff)"}}},
        {"profile",
         {{"type", "boolean"},
          {"description",
           "bdf, adams, dirk, erk: time the right-hand side, the Jacobian and the linear solver (stats.json "
           "\"profile\")"}}},
        {"state_limit", doc(positive, "a state beyond this stops the run")},
        {"zeno_events", {{"type", "integer"}, {"minimum", 1}, {"description", "Zeno guard: events ..."}}},
        {"zeno_window", doc(positive, "... within this many seconds")},
        {"output_times",
         {{"description", "rows at these instants instead of output_interval: a list, or a log-spaced or linear range"},
          {"oneOf",
           json::array(
               {{{"type", "array"}, {"minItems", 1}, {"items", {{"type", "number"}}}},
                {{"type", "object"},
                 {"additionalProperties", false},
                 {"required", {"log_from", "to", "per_decade"}},
                 {"properties",
                  {{"log_from", positive}, {"to", positive}, {"per_decade", {{"type", "integer"}, {"minimum", 1}}}}}},
                {{"type", "object"},
                 {"additionalProperties", false},
                 {"required", {"from", "to", "num"}},
                 {"properties",
                  {{"from", {{"type", "number"}}},
                   {"to", {{"type", "number"}}},
                   {"num", {{"type", "integer"}, {"minimum", 1}}}}}}})}}},
        {"state_atol",
         {{"type", "object"},
          {"description",
           "absolute tolerances of chosen blocks' states (bdf, adams): {\"block\": atol or [one per state]}"},
          {"additionalProperties",
           {{"oneOf", json::array({positive, {{"type", "array"}, {"minItems", 1}, {"items", positive}}})}}}}}}}};
}

json plots_schema() {
  // Text that reaches gnuplot: no control characters (the loader says where).
  const json text = {{"type", "string"}, {"pattern", "^[^\\u0000-\\u001f\\u007f]*$"}};
  const json series = {{"type", "object"},
                       {"required", {"signal"}},
                       {"additionalProperties", false},
                       {"properties",
                        {{"signal", {{"type", "string"}, {"description", "block.port[i]"}}},
                         {"label", text},
                         {"dashed", {{"type", "boolean"}, {"description", "draw the curve dashed"}}}}}};
  const json panel = {
      {"type", "object"},
      {"required", {"series"}},
      {"additionalProperties", false},
      {"properties",
       {{"ylabel", text},
        {"series", {{"type", "array"}, {"minItems", 1}, {"items", series}}},
        {"skip_until", {{"type", "number"}}},
        {"log_y", {{"type", "boolean"}, {"description", "|y| on a logarithmic axis"}}},
        {"x", {{"type", "string"}, {"description", "a logged column: draw the series against it (an XY panel)"}}},
        {"xlabel", text},
        {"yrange", {{"type", "array"}, {"minItems", 2}, {"maxItems", 2}, {"items", {{"type", "number"}}}}}}}};
  const json plot = {
      {"type", "object"},
      {"required", {"file", "panels"}},
      {"additionalProperties", false},
      {"properties",
       {{"file", {{"type", "string"}, {"pattern", "^[^/\\\\.][^/\\\\]*\\.(png|svg|pdf)$"}, {"minLength", 5}}},
        {"title", text},
        {"panels", {{"type", "array"}, {"minItems", 1}, {"items", panel}}}}}};
  return {{"type", "array"}, {"items", plot}};
}

}  // namespace

json param_schema(const ParamSpec& p) {
  json s;
  switch (p.type) {
    case ParamType::Number:
      s = number_schema(p);
      break;
    case ParamType::Integer:
      s = number_schema(p, "integer");
      break;
    case ParamType::Bool:
      s = {{"type", "boolean"}};
      break;
    case ParamType::String:
      s = {{"type", "string"}};
      if (!p.choices.empty()) s["enum"] = p.choices;
      break;
    case ParamType::Vector: {
      const json element = number_schema(p);
      s = {{"oneOf", json::array({element, {{"type", "array"}, {"minItems", 1}, {"items", element}}})}};
      break;
    }
    case ParamType::Matrix: {
      const json element = number_schema(p);
      const json row = {{"type", "array"}, {"minItems", 1}, {"items", element}};
      s = {{"oneOf", json::array({element, {{"type", "array"}, {"minItems", 1}, {"items", row}}})}};
      break;
    }
    case ParamType::Object:
      s = {{"type", "object"}};
      break;
    case ParamType::Json:
      s = p.json_schema.is_null() ? json::object() : p.json_schema;
      break;
  }
  s["description"] = p.description + (p.computed_default.empty() ? "" : " (default: " + p.computed_default + ")");
  if (p.default_value) s["default"] = *p.default_value;
  if (p.example_value) s["examples"] = json::array({*p.example_value});
  return s;
}

namespace {

// The "blocks" items' choices: one per block type of the registry, and the subsystem
// instance.
// The schema of a "blocks" item. A block of a type has its parameters checked by an
// if/then per type (not a oneOf over the types), so that a validator points at the bad key
// ("blocks/2/params: 'm22' was unexpected") instead of "not valid under any of the given
// schemas"; an item with "subsystem" is a subsystem instance.
json block_item_schema(const BlockRegistry& registry) {
  json names = json::array(), per_type = json::array();
  for (const BlockType* t : registry.types()) {
    json props = json::object(), required = json::array();
    for (const auto& p : t->params) {
      props[p.name] = param_schema(p);
      if (p.required()) required.push_back(p.name);
    }
    json params = {{"type", "object"}, {"additionalProperties", false}, {"properties", props}};
    if (!required.empty()) params["required"] = required;
    names.push_back(t->name);
    // Without "params" a type with required parameters is incomplete: required then too.
    json then = {{"title", t->name}, {"description", t->description}, {"properties", {{"params", params}}}};
    if (!required.empty()) then["required"] = {"params"};
    per_type.push_back(
        {{"if", {{"properties", {{"type", {{"const", t->name}}}}}, {"required", {"type"}}}}, {"then", then}});
  }
  const json typed = {{"type", "object"},
                      {"required", {"name", "type"}},
                      {"additionalProperties", false},
                      {"properties",
                       {{"name", {{"type", "string"}, {"pattern", kName}}},
                        {"type", {{"enum", names}, {"description", "the block type (`blocksim blocks` lists them)"}}},
                        {"description", {{"type", "string"}}},
                        {"params", {{"type", "object"}}}}},
                      {"allOf", per_type}};
  const json subsystem = {
      {"title", "subsystem"},
      {"description", "a diagram file used as a block (its \"interface\" says what it exposes)"},
      {"type", "object"},
      {"required", {"name", "subsystem"}},
      {"additionalProperties", false},
      {"properties",
       {{"name", {{"type", "string"}, {"pattern", kName}}},
        {"subsystem", {{"type", "string"}, {"pattern", "\\.json$"}}},
        {"description", {{"type", "string"}}},
        {"sample_time",
         {{"description",
           "makes it a sampled subsystem: Ts or [Ts, offset] [s]; inputs sampled and outputs held at each hit"},
          {"oneOf",
           json::array({{{"type", "number"}, {"exclusiveMinimum", 0}},
                        {{"type", "array"}, {"items", {{"type", "number"}}}, {"minItems", 1}, {"maxItems", 2}}})}}},
        {"method",
         {{"enum", {"euler", "rk4", "exact"}},
          {"description",
           "how a sampled subsystem advances its inner states over a period: euler, rk4 (the default), exact (e^(M "
           "Ts): linear time-invariant inner blocks)"}}},
        {"substeps",
         {{"type", "integer"},
          {"minimum", 1},
          {"maximum", 1000000},
          {"description", "steps of Ts / substeps per period (default 1)"}}},
        {"params",
         {{"type", "object"},
          {"description",
           "values of the parameters the subsystem exposes, or of any inner block's as \"block.param\""}}}}}};
  return {{"type", "object"}, {"if", {{"required", {"subsystem"}}}}, {"then", subsystem}, {"else", typed}};
}

}  // namespace

json diagram_schema(const BlockRegistry& registry) {
  const json block_item = block_item_schema(registry);

  const json port_ref = {{"type", "string"}, {"pattern", kPortRef}};
  const json every = {{"type", "integer"},
                      {"minimum", 1},
                      {"maximum", 1000000000},
                      {"description", "log every k-th output time (events, t_start and t_final always)"}};
  const json exposed_many = {{"type", "object"},
                             {"propertyNames", {{"pattern", kName}}},
                             {"additionalProperties", string_or_strings(port_ref)}};
  // An exposed input may name the inner output that feeds it when the instance leaves it unconnected.
  const json exposed_inputs = {{"type", "object"},
                               {"propertyNames", {{"pattern", kName}}},
                               {"additionalProperties",
                                {{"oneOf",
                                  {string_or_strings(port_ref),
                                   {{"type", "object"},
                                    {"required", {"to"}},
                                    {"additionalProperties", false},
                                    {"properties", {{"to", string_or_strings(port_ref)}, {"default", port_ref}}}}}}}}};
  return {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
          {"title", "blocksim diagram"},
          {"description", "A block diagram for blocksim (README.md, \"Diagram format\")"},
          {"type", "object"},
          {"required", {"name", "blocks"}},
          {"additionalProperties", false},
          {"properties",
           {{"blocksim", {{"const", kDiagramFormatVersion}, {"description", "diagram format version"}}},
            {"name", {{"type", "string"}, {"pattern", "^[^\\u0000-\\u001f\\u007f]*$"}}},
            {"description", {{"type", "string"}}},
            {"blocks", {{"type", "array"}, {"items", block_item}}},
            {"connections",
             {{"type", "array"},
              {"items",
               {{"type", "object"},
                {"required", {"from", "to"}},
                {"additionalProperties", false},
                {"properties", {{"from", port_ref}, {"to", string_or_strings(port_ref)}}}}}}},
            {"simulation", simulation_schema()},
            {"log",
             {{"type", "array"},
              {"items",
               {{"oneOf", json::array({port_ref,
                                       {{"type", "object"},
                                        {"required", {"signal"}},
                                        {"additionalProperties", false},
                                        {"properties", {{"signal", port_ref}, {"every", every}}}}})}}}}},
            {"output",
             {{"type", "object"},
              {"additionalProperties", false},
              {"description", "result files: formats and the decimation of signals without their own every"},
              {"properties",
               {{"format", string_or_strings({{"enum", {"csv", "hdf5", "mat"}}})},
                {"every", every},
                {"compression",
                 {{"type", "string"},
                  {"pattern", "^(none|gzip|gzip:[1-9])$"},
                  {"description", "HDF5 datasets: none (default, fastest) or shuffle + deflate"}}}}}}},
            {"plots", plots_schema()},
            {"reference",
             {{"type", "object"},
              {"description",
               "a known solution at one instant (blocksim compare reports significant correct digits against it)"},
              {"required", {"t", "values"}},
              {"additionalProperties", false},
              {"properties",
               {{"t", {{"type", "number"}}},
                {"values",
                 {{"type", "object"},
                  {"minProperties", 1},
                  {"additionalProperties",
                   {{"oneOf", json::array({{{"type", "number"}},
                                           {{"type", "array"}, {"minItems", 1}, {"items", {{"type", "number"}}}}})}}}}},
                {"source", {{"type", "string"}}}}}}},
            {"plugins", {{"type", "array"}, {"items", {{"type", "string"}, {"minLength", 1}}}}},
            {"flattened",
             {{"type", "array"},
              {"description",
               "written by blocksim in results folders (diagram.flat.json): the files a flattened "
               "diagram was made from; its block names hold '/' and are not checked by this schema"}}},
            {"subsystems",
             {{"type", "array"},
              {"description",
               "written by blocksim in flattened diagrams only: the subsystem instances the blocks "
               "came from, their exposed ports and their sampling (sample_time, method, substeps)"},
              {"items", {{"type", "object"}, {"required", {"name"}}}}}},
            {"interface",
             {{"type", "object"},
              {"additionalProperties", false},
              {"properties",
               {{"inputs", exposed_inputs},
                {"outputs",
                 {{"type", "object"}, {"propertyNames", {{"pattern", kName}}}, {"additionalProperties", port_ref}}},
                {"params", exposed_many}}}}}}}};
}

}  // namespace blocksim
