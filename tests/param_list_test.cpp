// ParamList: each parameter declared once, bound to the settings member it fills; a block's
// own checks name the parameter by its member.
#include <cstring>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "framework/core/param_list.hpp"
#include "test_support.hpp"

namespace blocksim {
namespace {

using nlohmann::json;
using namespace blocksim::testing;

struct Inner {
  double gain = 0;
  std::optional<Eigen::VectorXd> extra;
};

struct Every {
  double x = 0;
  int n = 0;
  long big = 0;
  bool on = false;
  std::string kind;
  Eigen::VectorXd v;
  Eigen::MatrixXd m;
  json obj;
  std::optional<double> computed;
  Given<double> given;
  Inner inner;
};

ParamList<Inner> inner_list() {
  ParamList<Inner> p;
  p.add(&Inner::gain, ParamSpec::number("gain", 2.0, "inner gain"));
  p.add(&Inner::extra, ParamSpec::vector("extra", std::nullopt, "extra").defaults_to("gain"));
  return p;
}

ParamList<Every> every_list() {
  ParamList<Every> p;
  p.add(&Every::x, ParamSpec::number("x", 1.5, "x"));
  p.add(&Every::n, ParamSpec::integer("n", 3, "n"));
  p.add(&Every::big, ParamSpec::integer("big", 7, "big"));
  p.add(&Every::on, ParamSpec::boolean("on", true, "on"));
  p.add(&Every::kind, ParamSpec::string("kind", "a", {"a", "b"}, "kind"));
  p.add(&Every::v, ParamSpec::vector("v", json::array({1, 2}), "v"));
  p.add(&Every::m, ParamSpec::matrix("m", 4.0, "m"));
  p.add(&Every::obj, ParamSpec::object("obj", {{"k", 1}}, "obj"));
  p.add(&Every::computed, ParamSpec::number("computed", std::nullopt, "c").defaults_to("x"));
  p.add(&Every::given, ParamSpec::number("given", 9.0, "g"));
  p.add_group(&Every::inner, inner_list());
  return p;
}

TEST(ParamList, FillsEveryMemberFromTheValuesGivenAndTheDefaults) {
  const auto list = every_list();
  ASSERT_EQ(list.specs().size(), 12u);
  const Every d = list.fill(Params::from_json(list.specs(), json::object()));
  EXPECT_EQ(d.x, 1.5);
  EXPECT_EQ(d.n, 3);
  EXPECT_EQ(d.big, 7);
  EXPECT_TRUE(d.on);
  EXPECT_EQ(d.kind, "a");
  EXPECT_EQ(d.v, Eigen::Vector2d(1, 2));
  EXPECT_EQ(d.m(0, 0), 4.0);
  EXPECT_EQ(d.obj, json({{"k", 1}}));
  EXPECT_FALSE(d.computed.has_value());
  EXPECT_EQ(d.given.value, 9.0);
  EXPECT_FALSE(d.given.given);
  EXPECT_EQ(d.inner.gain, 2.0);
  EXPECT_FALSE(d.inner.extra.has_value());

  const json given = {{"x", -2.0},       {"n", 5},         {"big", 11},     {"on", false},
                      {"kind", "b"},     {"v", {3, 4, 5}}, {"m", {{1, 2}}}, {"obj", {{"z", 0}}},
                      {"computed", 8.0}, {"given", 9.0},   {"gain", 6.0},   {"extra", 0.5}};
  const Every s = list.fill(Params::from_json(list.specs(), given));
  EXPECT_EQ(s.x, -2.0);
  EXPECT_EQ(s.n, 5);
  EXPECT_EQ(s.big, 11);
  EXPECT_FALSE(s.on);
  EXPECT_EQ(s.kind, "b");
  EXPECT_EQ(s.v, Eigen::Vector3d(3, 4, 5));
  EXPECT_EQ(s.m.cols(), 2);
  EXPECT_EQ(s.obj, json({{"z", 0}}));
  ASSERT_TRUE(s.computed.has_value());
  EXPECT_EQ(*s.computed, 8.0);
  EXPECT_EQ(s.given.value, 9.0);
  EXPECT_TRUE(s.given.given);  // given, even though equal to the default
  EXPECT_EQ(s.inner.gain, 6.0);
  ASSERT_TRUE(s.inner.extra.has_value());
  EXPECT_EQ(s.inner.extra->size(), 1);
}

TEST(ParamList, NamesTheParameterOfAMemberIncludingGroupMembersAndElements) {
  const auto list = every_list();
  const Every s = list.fill(Params::from_json(list.specs(), {{"extra", {1, 2, 3}}}));
  EXPECT_EQ(list.name_of(s, &s.x), "x");
  EXPECT_EQ(list.name_of(s, &s.given), "given");
  EXPECT_EQ(list.name_of(s, &s.given.value), "given");
  EXPECT_EQ(list.name_of(s, &s.given.given), "given");  // inside the member, not at its start
  EXPECT_EQ(list.name_of(s, &s.computed), "computed");
  EXPECT_EQ(list.name_of(s, &s.inner.gain), "gain");
  EXPECT_EQ(list.name_of(s, &*s.inner.extra), "extra");
  const double elsewhere = 0;
  EXPECT_EQ(list.name_of(s, &elsewhere), "");

  try {
    list.naming_errors(s, [&]() -> int { reject(*s.inner.extra, "must have 2 elements"); });
    ADD_FAILURE() << "no ParamError";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.param(), "extra");
    EXPECT_STREQ(e.what(), "extra must have 2 elements");
  }
  try {
    list.naming_errors(s, [&]() -> int { reject_at(s.obj, "/k", ": must be > 0"); });
    ADD_FAILURE() << "no ParamError";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.param(), "obj/k");
    EXPECT_STREQ(e.what(), "obj/k: must be > 0");
  }
}

TEST(ParamList, DeclarationMistakesAreRefusedWhenTheTypeIsMade) {
  ParamList<Every> p;
  // A vector cannot fill a double, a number cannot fill a string.
  EXPECT_THROW(p.add(&Every::x, ParamSpec::vector("x", 1.0, "x")), std::invalid_argument);
  EXPECT_THROW(p.add(&Every::kind, ParamSpec::number("kind", 1.0, "k")), std::invalid_argument);
  p.add(&Every::x, ParamSpec::number("x", 1.0, "x"));
  EXPECT_THROW(p.add(&Every::x, ParamSpec::number("x", 2.0, "again")), std::invalid_argument);
  // A computed default needs a std::optional member; a std::optional is only for one.
  EXPECT_THROW(p.add(&Every::m, ParamSpec::matrix("m", std::nullopt, "m").defaults_to("rule")), std::invalid_argument);
  EXPECT_THROW(p.add(&Every::computed, ParamSpec::number("computed", 1.0, "c")), std::invalid_argument);
  // A group whose names clash with what is declared.
  ParamList<Every> q;
  q.add(&Every::n, ParamSpec::integer("gain", 1, "clash"));
  EXPECT_THROW(q.add_group(&Every::inner, inner_list()), std::invalid_argument);
}

// Through the loader: a block's cross-check on a member is reported at that parameter's path.
std::string one_block(const std::string& type, const std::string& params) {
  return R"({"name": "t", "blocks": [{"name": "b", "type": ")" + type + R"(", "params": )" + params + "}]}";
}

TEST(ParamList, ABlocksRejectionIsReportedAtTheParameterOfTheMember) {
  Diagnostics d = problems(one_block("gain", R"({"k": [[1, 2, 3]], "size": 2})"));
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/size", "size 2 disagrees with the 3 columns of k")) << dump(d);

  // A member of a group (the NMPC gains of estimator 49).
  d = problems(one_block("uncertainty_estimator_49", R"({"K1": [1, 2, 3]})"));
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/K1", "K1 must have 1 or 2 elements (one per joint of the model), got 3"))
      << dump(d);

  // A value inside an object parameter.
  d = problems(one_block("nmpc_law", R"({"model": {"m1": -1}})"));
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/model/m1", "model/m1: parameter m1 must be > 0, got -1")) << dump(d);

  // Given<T>: a defaulted value the diagram also gives.
  d = problems(one_block("uncertainty_estimator_45", R"({"P": 1e6, "Q": 1})"));
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/Q", "Q: give P or Q, not both")) << dump(d);
  EXPECT_NO_THROW(registry().create("uncertainty_estimator_45", {{"Q", 1}}));

  // An element index follows the name directly.
  d = problems(one_block("mux", R"({"sizes": [1, 0.5]})"));
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/sizes", "sizes[1] must be a whole number")) << dump(d);
}

// Every built-in type builds from its defaults alone (or, for a type that takes its data
// one way or another, such as a lookup table inline or from a file, says what must be
// given), and each default is the one the block uses: given explicitly at the value
// `blocks` lists, every parameter makes the same block (ports, sizes, initial state to the
// bit) as leaving it out.
TEST(ParamList, EveryBuiltInTypeBuildsFromItsDeclaredDefaults) {
  int compared = 0;
  for (const BlockType* t : registry().types()) {
    bool required = false;
    for (const auto& p : t->params) required = required || p.required();
    if (required) continue;
    BlockPtr implicit, explicit_;
    try {
      implicit = registry().create(t->name);
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("must be given (or a table)"), std::string::npos) << t->name << e.what();
      continue;
    }
    nlohmann::json given = nlohmann::json::object();
    for (const auto& p : t->params)
      if (p.default_value && p.computed_default.empty()) given[p.name] = *p.default_value;
    ASSERT_NO_THROW(explicit_ = registry().create(t->name, given)) << t->name << " with " << given.dump();
    ASSERT_EQ(implicit->num_inputs(), explicit_->num_inputs()) << t->name;
    ASSERT_EQ(implicit->num_outputs(), explicit_->num_outputs()) << t->name;
    for (int i = 0; i < implicit->num_outputs(); ++i)
      EXPECT_EQ(implicit->output_port(i).size, explicit_->output_port(i).size) << t->name;
    ASSERT_EQ(implicit->num_states(), explicit_->num_states()) << t->name;
    const Eigen::VectorXd a = implicit->initial_state(), b = explicit_->initial_state();
    if (a.size() > 0) {  // memcmp of a block without states would get null pointers
      EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())), 0) << t->name;
    }
    ++compared;
  }
  EXPECT_GE(compared, 20);
}

}  // namespace
}  // namespace blocksim
