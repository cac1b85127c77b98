#include "framework/expressions/expression_system.hpp"

#include <muParser.h>

#include <algorithm>
#include <cctype>
#include <cmath>

#include "framework/params.hpp"

namespace blocksim::expr {

namespace {

// Letters, digits and '_' as muParser's defaults, plus brackets: "q[0]" is one name.
const char* const kNameChars = "0123456789_abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ[]";

[[noreturn]] void fail(const Origin& where, const std::string& message) {
  throw ParamError(where.member, where.subpath, message);
}

bool is_identifier(const std::string& s) {
  // name or name[index]
  std::size_t i = 0;
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  while (i < s.size() && (std::isalnum(static_cast<unsigned char>(s[i])) || s[i] == '_')) ++i;
  if (i == s.size()) return true;
  if (s[i] != '[' || s.back() != ']' || i + 2 >= s.size()) return false;
  for (std::size_t k = i + 1; k + 1 < s.size(); ++k)
    if (!std::isdigit(static_cast<unsigned char>(s[k]))) return false;
  return true;
}

// The position of an assignment '=' in `s` (not part of ==, <=, >=, !=), or npos.
std::size_t assignment_at(const std::string& s) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '=') continue;
    const char prev = i > 0 ? s[i - 1] : ' ';
    const char next = i + 1 < s.size() ? s[i + 1] : ' ';
    if (next == '=') {
      ++i;
      continue;
    }
    if (prev == '<' || prev == '>' || prev == '!' || prev == '=') continue;
    return i;
  }
  return std::string::npos;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\n");
  if (a == std::string::npos) return {};
  const auto b = s.find_last_not_of(" \t\n");
  return s.substr(a, b - a + 1);
}

// muParser's message without its own "at position N" (blocksim says "column N+1").
std::string clean_message(std::string m) {
  for (const char* tail : {" at expression position ", " at position "}) {
    const auto at = m.find(tail);
    if (at != std::string::npos) {
      auto end = at + std::string(tail).size();
      while (end < m.size() && std::isdigit(static_cast<unsigned char>(m[end]))) ++end;
      m.erase(at, end - at);
    }
  }
  while (!m.empty() && (m.back() == '.' || m.back() == ' ')) m.pop_back();
  if (!m.empty()) m[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(m[0])));
  return m;
}

// Functions muParser lacks that users of C, MATLAB and Simulink's Fcn block expect.
double f_floor(double x) { return std::floor(x); }
double f_ceil(double x) { return std::ceil(x); }
double f_trunc(double x) { return std::trunc(x); }
double f_cbrt(double x) { return std::cbrt(x); }
double f_erf(double x) { return std::erf(x); }
double f_fmod(double a, double b) { return std::fmod(a, b); }
double f_pow(double a, double b) { return std::pow(a, b); }
double f_hypot(double a, double b) { return std::hypot(a, b); }

void add_functions(mu::Parser& p) {
  p.DefineNameChars(kNameChars);
  p.DefineFun("floor", f_floor);
  p.DefineFun("ceil", f_ceil);
  p.DefineFun("trunc", f_trunc);
  p.DefineFun("cbrt", f_cbrt);
  p.DefineFun("erf", f_erf);
  p.DefineFun("fmod", f_fmod);
  p.DefineFun("pow", f_pow);
  p.DefineFun("hypot", f_hypot);
  p.DefineConst("pi", 3.14159265358979323846);
}

const char* const kFunctions =
    "functions: sin cos tan asin acos atan atan2 sinh cosh tanh asinh acosh atanh exp ln log "
    "(natural) log2 log10 sqrt cbrt pow hypot abs sign rint floor ceil trunc fmod erf min max "
    "sum avg; operators + - * / ^ == != < <= > >= && || and c ? a : b";

}  // namespace

ExpressionSystem::ExpressionSystem() = default;
ExpressionSystem::~ExpressionSystem() = default;
ExpressionSystem::ExpressionSystem(ExpressionSystem&&) noexcept = default;
ExpressionSystem& ExpressionSystem::operator=(ExpressionSystem&&) noexcept = default;

void ExpressionSystem::check_name(const std::string& name, const Origin& where) const {
  if (!is_identifier(name))
    fail(where, ": \"" + name + "\" is not a valid name (a letter or '_', then letters, digits, '_')");
  static const std::vector<std::string> reserved = {"pi", "_pi", "_e"};
  for (const auto& s : slots_)
    if (s.name == name) fail(where, ": the name \"" + name + "\" is taken (names: " + known_names() + ")");
  for (const auto& c : constants_)
    if (c.first == name) fail(where, ": the name \"" + name + "\" is taken (names: " + known_names() + ")");
  if (std::find(reserved.begin(), reserved.end(), name) != reserved.end())
    fail(where, ": \"" + name + "\" is reserved");
  mu::Parser p;
  add_functions(p);
  const auto& funs = p.GetFunDef();
  if (funs.count(name)) fail(where, ": \"" + name + "\" is the name of a function");
}

int ExpressionSystem::add_variable(const std::string& name, const Origin& where) {
  check_name(name, where);
  slots_.push_back({name, false});
  return static_cast<int>(slots_.size()) - 1;
}

void ExpressionSystem::add_constant(const std::string& name, double value, const Origin& where) {
  check_name(name, where);
  if (!std::isfinite(value)) fail(where, ": must be a finite number");
  constants_.emplace_back(name, value);
}

void ExpressionSystem::define_all(mu::Parser& p, double* storage) const {
  add_functions(p);
  for (std::size_t i = 0; i < slots_.size(); ++i) p.DefineVar(slots_[i].name, storage + i);
  for (const auto& [name, value] : constants_) p.DefineConst(name, value);
}

std::vector<int> ExpressionSystem::parse(const std::string& text, const Origin& where, int column0) const {
  if (trim(text).empty()) fail(where, ": the expression is empty");
  const auto eq = assignment_at(text);
  if (eq != std::string::npos)
    fail(where, ": column " + std::to_string(column0 + static_cast<int>(eq) + 1) +
                    ": '=' assigns; an expression cannot (write a definition \"name = ...\" in "
                    "\"definitions\"; compare with ==)");
  std::vector<double> storage(slots_.size(), 0.0);
  mu::Parser p;
  define_all(p, storage.data());
  try {
    p.SetExpr(text);
    p.Eval();
    if (p.GetNumResults() != 1)
      fail(where, ": one expression expected, found " + std::to_string(p.GetNumResults()) +
                      " separated by commas");
    std::vector<int> reads;
    for (const auto& [name, ptr] : p.GetUsedVar()) reads.push_back(static_cast<int>(ptr - storage.data()));
    std::sort(reads.begin(), reads.end());
    return reads;
  } catch (const mu::Parser::exception_type& e) {
    std::string msg = clean_message(e.GetMsg());
    if (e.GetCode() == mu::ecUNASSIGNABLE_TOKEN)
      msg = "unknown name \"" + e.GetToken() + "\" (names here: " + known_names() + "; " + kFunctions + ")";
    // muParser can report the end one past the text; say "the column after the last".
    const int pos = std::min(static_cast<int>(e.GetPos()), static_cast<int>(text.size()));
    fail(where, pos >= 0 ? ": column " + std::to_string(column0 + pos + 1) + ": " + msg : ": " + msg);
  }
}

int ExpressionSystem::add_definition(const std::string& text, const Origin& where) {
  const auto eq = assignment_at(text);
  if (eq == std::string::npos) fail(where, ": a definition reads \"name = expression\"");
  const std::string name = trim(text.substr(0, eq));
  check_name(name, where);
  const std::string rhs = text.substr(eq + 1);
  // The definition's own name is not readable in its expression yet.
  auto reads = parse(rhs, where, static_cast<int>(eq) + 1);
  Definition d{static_cast<int>(slots_.size()), name, rhs, std::move(reads)};
  slots_.push_back({name, true});
  defs_.push_back(std::move(d));
  return defs_.back().slot;
}

int ExpressionSystem::add_group(const std::vector<std::string>& expressions, const std::vector<Origin>& where) {
  Group g;
  std::vector<bool> used_def(defs_.size(), false);
  std::vector<int> direct;
  for (std::size_t i = 0; i < expressions.size(); ++i) {
    const auto r = parse(expressions[i], where.at(i), 0);
    direct.insert(direct.end(), r.begin(), r.end());
  }
  // Definitions read, directly or through other definitions (a definition reads earlier
  // ones only, so one backward pass closes the set).
  auto def_of_slot = [&](int slot) -> int {
    for (std::size_t k = 0; k < defs_.size(); ++k)
      if (defs_[k].slot == slot) return static_cast<int>(k);
    return -1;
  };
  for (int s : direct)
    if (int k = def_of_slot(s); k >= 0) used_def[static_cast<std::size_t>(k)] = true;
  for (std::size_t k = defs_.size(); k-- > 0;)
    if (used_def[k])
      for (int s : defs_[k].reads)
        if (int j = def_of_slot(s); j >= 0) used_def[static_cast<std::size_t>(j)] = true;
  std::vector<int> reads;
  for (int s : direct)
    if (!slots_[static_cast<std::size_t>(s)].definition) reads.push_back(s);
  for (std::size_t k = 0; k < defs_.size(); ++k) {
    if (!used_def[k]) continue;
    g.definitions.push_back(static_cast<int>(k));
    for (int s : defs_[k].reads)
      if (!slots_[static_cast<std::size_t>(s)].definition) reads.push_back(s);
    g.compiled += defs_[k].name + " = (" + defs_[k].text + "), ";
  }
  std::sort(reads.begin(), reads.end());
  reads.erase(std::unique(reads.begin(), reads.end()), reads.end());
  g.reads = std::move(reads);
  for (std::size_t i = 0; i < expressions.size(); ++i)
    g.compiled += (i ? ", (" : "(") + expressions[i] + ")";
  g.text = expressions;
  groups_.push_back(std::move(g));
  return static_cast<int>(groups_.size()) - 1;
}

int ExpressionSystem::group_size(int group) const {
  return static_cast<int>(groups_.at(static_cast<std::size_t>(group)).text.size());
}

const std::vector<int>& ExpressionSystem::slots_read(int group) const {
  return groups_.at(static_cast<std::size_t>(group)).reads;
}

std::string ExpressionSystem::known_names() const {
  std::string out;
  for (const auto& s : slots_) out += (out.empty() ? "" : ", ") + s.name;
  for (const auto& c : constants_) out += (out.empty() ? "" : ", ") + c.first;
  out += (out.empty() ? "" : ", ") + std::string("pi");
  return out;
}

std::unique_ptr<ExpressionWorkspace> ExpressionSystem::make_workspace() const {
  return std::make_unique<ExpressionWorkspace>(*this);
}

ExpressionWorkspace::ExpressionWorkspace(const ExpressionSystem& system)
    : values_(system.slots_.size(), 0.0) {
  for (const auto& g : system.groups_) {
    auto p = std::make_unique<mu::Parser>();
    system.define_all(*p, values_.data());
    if (g.text.empty()) {
      parsers_.push_back(nullptr);
      skip_.push_back(0);
      continue;
    }
    p->SetExpr(g.compiled);
    p->Eval();  // compiles the bytecode now: evaluations only run it
    parsers_.push_back(std::move(p));
    skip_.push_back(static_cast<int>(g.definitions.size()));
  }
  std::fill(values_.begin(), values_.end(), 0.0);
}

ExpressionWorkspace::~ExpressionWorkspace() = default;

const double* ExpressionWorkspace::eval(int group) {
  auto& p = parsers_[static_cast<std::size_t>(group)];
  if (!p) return nullptr;
  int n = 0;
  const double* r = p->Eval(n);
  return r + skip_[static_cast<std::size_t>(group)];
}

}  // namespace blocksim::expr
