#include "blocks/equations/expression_system.hpp"

#include <muParser.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>

#include "framework/core/params.hpp"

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

ExpressionSystem::ExpressionSystem() : probe_(std::make_unique<mu::Parser>()) { add_functions(*probe_); }
ExpressionSystem::~ExpressionSystem() = default;
ExpressionSystem::ExpressionSystem(ExpressionSystem&&) noexcept = default;
ExpressionSystem& ExpressionSystem::operator=(ExpressionSystem&&) noexcept = default;

namespace {
const std::unordered_set<std::string>& function_names() {
  static const std::unordered_set<std::string> names = [] {
    mu::Parser p;
    add_functions(p);
    std::unordered_set<std::string> out;
    for (const auto& f : p.GetFunDef()) out.insert(f.first);
    return out;
  }();
  return names;
}
}  // namespace

void ExpressionSystem::check_name(const std::string& name, const Origin& where) const {
  if (!is_identifier(name))
    fail(where, ": \"" + name + "\" is not a valid name (a letter or '_', then letters, digits, '_')");
  if (name.size() > static_cast<std::size_t>(mu::MaxLenIdentifier) - 1)
    fail(where, ": the name \"" + name.substr(0, 20) + "...\" is longer than " +
                    std::to_string(mu::MaxLenIdentifier - 1) + " characters");
  if (names_.count(name)) fail(where, ": the name \"" + name + "\" is taken (names: " + known_names() + ")");
  if (name == "pi" || name == "_pi" || name == "_e") fail(where, ": \"" + name + "\" is reserved");
  if (function_names().count(name)) fail(where, ": \"" + name + "\" is the name of a function");
}

void ExpressionSystem::probe_variable(const std::string& name, int slot) {
  probe_store_.push_back(0.0);
  probe_->DefineVar(name, &probe_store_.back());
  probe_slot_[&probe_store_.back()] = slot;
}

int ExpressionSystem::add_variable(const std::string& name, const Origin& where) {
  check_name(name, where);
  slots_.push_back({name, false});
  names_.insert(name);
  const int slot = static_cast<int>(slots_.size()) - 1;
  probe_variable(name, slot);
  return slot;
}

void ExpressionSystem::add_constant(const std::string& name, double value, const Origin& where) {
  check_name(name, where);
  if (!std::isfinite(value)) fail(where, ": must be a finite number");
  constants_.emplace_back(name, value);
  names_.insert(name);
  probe_->DefineConst(name, value);
}

void ExpressionSystem::define(mu::Parser& p, double* storage, const std::vector<int>* slots) const {
  add_functions(p);
  if (slots)
    for (int i : *slots) p.DefineVar(slots_[static_cast<std::size_t>(i)].name, storage + i);
  else
    for (std::size_t i = 0; i < slots_.size(); ++i) p.DefineVar(slots_[i].name, storage + i);
  for (const auto& [name, value] : constants_) p.DefineConst(name, value);
}

std::vector<int> ExpressionSystem::parse(const std::string& text, const Origin& where, int column0) {
  if (trim(text).empty()) fail(where, ": the expression is empty");
  if (text.size() >= static_cast<std::size_t>(mu::MaxLenExpression) - 16)
    fail(where, ": the expression is " + std::to_string(text.size()) + " characters long; muParser takes at most " +
                    std::to_string(mu::MaxLenExpression - 16) + " (split it with definitions)");
  // Only what an expression can hold reaches muParser: a clear error for anything else.
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (!(std::isalnum(c) || std::strchr(" \t_[]().,+-*/^<>=!&|?:", c) != nullptr) || c == 0)
      fail(where,
           ": column " + std::to_string(column0 + static_cast<int>(i) + 1) + ": unexpected character " +
               (c >= 32 && c < 127 ? "'" + std::string(1, static_cast<char>(c)) + "'" : "byte " + std::to_string(c)) +
               " (an expression holds names, numbers, operators + - * / ^ == != < <= > >= && || ?:, "
               "parentheses and commas)");
  }
  const auto eq = assignment_at(text);
  if (eq != std::string::npos)
    fail(where, ": column " + std::to_string(column0 + static_cast<int>(eq) + 1) +
                    ": '=' assigns; an expression cannot (write a definition \"name = ...\" in "
                    "\"definitions\"; compare with ==)");
  try {
    probe_->SetExpr(text);
    probe_->Eval();
    if (probe_->GetNumResults() != 1)
      fail(where,
           ": one expression expected, found " + std::to_string(probe_->GetNumResults()) + " separated by commas");
    std::vector<int> reads;
    for (const auto& [name, ptr] : probe_->GetUsedVar()) reads.push_back(probe_slot_.at(ptr));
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
  const int slot = static_cast<int>(slots_.size());
  slots_.push_back({name, true});
  names_.insert(name);
  def_of_slot_[slot] = static_cast<int>(defs_.size());
  defs_.push_back({slot, name, rhs, std::move(reads)});
  probe_variable(name, slot);
  return slot;
}

std::vector<int> ExpressionSystem::definitions_for(const std::vector<int>& slots) const {
  // A definition reads earlier ones only, so one backward pass closes the set.
  std::vector<bool> used(defs_.size(), false);
  for (int s : slots)
    if (auto it = def_of_slot_.find(s); it != def_of_slot_.end()) used[static_cast<std::size_t>(it->second)] = true;
  for (std::size_t k = defs_.size(); k-- > 0;)
    if (used[k])
      for (int s : defs_[k].reads)
        if (auto it = def_of_slot_.find(s); it != def_of_slot_.end()) used[static_cast<std::size_t>(it->second)] = true;
  std::vector<int> out;
  for (std::size_t k = 0; k < defs_.size(); ++k)
    if (used[k]) out.push_back(static_cast<int>(k));
  return out;
}

int ExpressionSystem::add_group(const std::vector<std::string>& expressions, const std::vector<Origin>& where) {
  Group g;
  std::vector<std::vector<int>> direct(expressions.size());
  std::vector<int> all_direct;
  for (std::size_t i = 0; i < expressions.size(); ++i) {
    direct[i] = parse(expressions[i], where.at(i), 0);
    all_direct.insert(all_direct.end(), direct[i].begin(), direct[i].end());
  }
  // The variables read, through the definitions.
  std::vector<int> reads;
  for (int s : all_direct)
    if (!slots_[static_cast<std::size_t>(s)].definition) reads.push_back(s);
  for (int k : definitions_for(all_direct))
    for (int s : defs_[static_cast<std::size_t>(k)].reads)
      if (!slots_[static_cast<std::size_t>(s)].definition) reads.push_back(s);
  std::sort(reads.begin(), reads.end());
  reads.erase(std::unique(reads.begin(), reads.end()), reads.end());
  g.reads = std::move(reads);
  // Chunks: as many expressions as fit, each chunk with the definitions they need.
  const std::size_t limit = static_cast<std::size_t>(mu::MaxLenExpression) - 64;
  auto compile = [&](std::size_t first, std::size_t count, Chunk& c) {
    std::vector<int> slots;
    for (std::size_t i = first; i < first + count; ++i) slots.insert(slots.end(), direct[i].begin(), direct[i].end());
    const std::vector<int> defs = definitions_for(slots);
    c = Chunk{};
    c.first = static_cast<int>(first);
    c.count = static_cast<int>(count);
    c.skip = static_cast<int>(defs.size());
    c.slots = slots;
    for (int k : defs) {
      const auto& def = defs_[static_cast<std::size_t>(k)];
      c.slots.push_back(def.slot);
      c.slots.insert(c.slots.end(), def.reads.begin(), def.reads.end());
    }
    std::sort(c.slots.begin(), c.slots.end());
    c.slots.erase(std::unique(c.slots.begin(), c.slots.end()), c.slots.end());
    for (int k : defs)
      c.compiled += defs_[static_cast<std::size_t>(k)].name + " = (" + defs_[static_cast<std::size_t>(k)].text + "), ";
    for (std::size_t i = first; i < first + count; ++i) c.compiled += (i > first ? ", (" : "(") + expressions[i] + ")";
    return c.compiled.size() < limit;
  };
  for (std::size_t first = 0; first < expressions.size();) {
    Chunk best;
    if (!compile(first, 1, best))
      fail(where.at(first), ": with the definitions it reads, this expression is " +
                                std::to_string(best.compiled.size()) + " characters long; muParser compiles at most " +
                                std::to_string(limit) + " at once (read fewer or shorter definitions)");
    // Grow the chunk while it fits (doubling, then one by one).
    std::size_t count = 1;
    for (std::size_t step = 1; first + count < expressions.size();) {
      Chunk c;
      const std::size_t n = std::min(count + step, expressions.size() - first);
      if (compile(first, n, c)) {
        best = std::move(c);
        count = n;
        step *= 2;
      } else if (step > 1) {
        step = 1;
      } else {
        break;
      }
    }
    g.chunks.push_back(std::move(best));
    first += count;
  }
  // Each chunk compiles (checked now: a run context's compile cannot fail later).
  for (const auto& c : g.chunks) {
    try {
      probe_->SetExpr(c.compiled);
      probe_->Eval();
    } catch (const mu::Parser::exception_type& e) {
      fail(where.at(static_cast<std::size_t>(c.first)),
           ": these expressions do not compile together: " + clean_message(e.GetMsg()));
    }
  }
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
  // The first 60 names are enough to see what is there.
  std::string out;
  std::size_t n = 0;
  for (const auto& s : slots_)
    if (n++ < 60) out += (out.empty() ? "" : ", ") + s.name;
  for (const auto& c : constants_)
    if (n++ < 60) out += (out.empty() ? "" : ", ") + c.first;
  if (n > 60) out += ", ... (" + std::to_string(n - 60) + " more)";
  out += (out.empty() ? "" : ", ") + std::string("pi");
  return out;
}

std::unique_ptr<ExpressionWorkspace> ExpressionSystem::make_workspace() const {
  return std::make_unique<ExpressionWorkspace>(*this);
}

ExpressionWorkspace::ExpressionWorkspace(const ExpressionSystem& system) : values_(system.slots_.size(), 0.0) {
  for (const auto& g : system.groups_) {
    std::vector<Compiled> chunks;
    for (const auto& c : g.chunks) {
      Compiled k;
      k.parser = std::make_unique<mu::Parser>();
      system.define(*k.parser, values_.data(), &c.slots);
      k.parser->SetExpr(c.compiled);
      k.parser->Eval();  // compiles the bytecode now: evaluations only run it
      k.first = c.first;
      k.count = c.count;
      k.skip = c.skip;
      chunks.push_back(std::move(k));
    }
    results_.emplace_back(chunks.size() > 1 ? g.text.size() : 0, 0.0);
    groups_.push_back(std::move(chunks));
  }
  std::fill(values_.begin(), values_.end(), 0.0);
}

ExpressionWorkspace::~ExpressionWorkspace() = default;

const double* ExpressionWorkspace::eval(int group) {
  auto& chunks = groups_[static_cast<std::size_t>(group)];
  if (chunks.empty()) return nullptr;
  int n = 0;
  if (chunks.size() == 1) return chunks[0].parser->Eval(n) + chunks[0].skip;
  double* out = results_[static_cast<std::size_t>(group)].data();
  for (auto& c : chunks) {
    const double* r = c.parser->Eval(n) + c.skip;
    std::copy(r, r + c.count, out + c.first);
  }
  return out;
}

}  // namespace blocksim::expr
