#include "trainer/flags.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "core/error.h"

namespace projmark::trainer {

Flags::Flags(std::string program, std::string summary, std::vector<FlagSpec> specs)
    : program_(std::move(program)), summary_(std::move(summary)), specs_(std::move(specs)) {}

const FlagSpec& Flags::spec(const std::string& name) const {
  for (const FlagSpec& s : specs_)
    if (s.name == name) return s;
  throw std::logic_error("undeclared flag " + name);
}

std::string Flags::usage() const {
  std::ostringstream o;
  o << "usage: " << program_ << " [flags]\n" << summary_ << "\n\nflags:\n";
  for (const FlagSpec& s : specs_) {
    std::string left = s.name;
    if (s.type != FlagType::Switch)
      left += s.type == FlagType::Int ? " N" : s.type == FlagType::Double ? " R" : " VALUE";
    o << "  " << left;
    for (std::size_t k = left.size(); k < 30; ++k) o << ' ';
    o << s.help;
    if (!s.choices.empty()) {
      o << " (";
      for (std::size_t k = 0; k < s.choices.size(); ++k) o << (k ? "|" : "") << s.choices[k];
      o << ")";
    }
    if (!s.defaultValue.empty()) o << " [default " << s.defaultValue << "]";
    o << "\n";
  }
  return o.str();
}

std::optional<int> Flags::parse(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-help") {  // not -h: that is the window height
      std::fputs(usage().c_str(), stdout);
      return 0;
    }
    const FlagSpec* s = nullptr;
    for (const FlagSpec& f : specs_)
      if (f.name == a) s = &f;
    if (!s) throw InputError("unknown flag '" + a + "' (see " + program_ + " --help)");
    if (s->type == FlagType::Switch) {
      values_[a] = "1";
      continue;
    }
    if (i + 1 >= argc) throw InputError(a + ": expected a value after it");
    const std::string v = argv[++i];
    if (s->type == FlagType::Int || s->type == FlagType::Double) {
      std::size_t used = 0;
      double x = 0;
      try {
        x = std::stod(v, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      const bool integral = s->type == FlagType::Int;
      if (used != v.size() || !std::isfinite(x) || (integral && x != std::floor(x)))
        throw InputError(a + ": expected " + (integral ? "an integer" : "a number") + ", got '" +
                         v + "'");
      if (x < s->min || x > s->max) {
        std::ostringstream o;
        o << a << ": expected a value in [" << s->min << ", " << s->max << "], got " << v;
        throw InputError(o.str());
      }
    } else if (!s->choices.empty()) {
      bool ok = false;
      for (const std::string& c : s->choices) ok |= c == v;
      if (!ok) {
        std::string list;
        for (const std::string& c : s->choices) list += (list.empty() ? "" : ", ") + c;
        throw InputError(a + ": expected one of " + list + ", got '" + v + "'");
      }
    }
    values_[a] = v;
  }
  return std::nullopt;
}

std::string Flags::raw(const std::string& name) const {
  auto it = values_.find(name);
  return it != values_.end() ? it->second : spec(name).defaultValue;
}

long long Flags::integer(const std::string& name) const {
  return std::stoll(raw(name));
}
double Flags::real(const std::string& name) const {
  return std::stod(raw(name));
}
std::string Flags::text(const std::string& name) const {
  return raw(name);
}

}  // namespace projmark::trainer
