// opencv_traincascade-style single-dash flags ("-numPos 1000") declared in a
// table with type, default, bounds and help, next to our own double-dash
// options ("--seed 3"). Unknown flags, missing or malformed values and values
// out of range are InputErrors (exit 2) naming the flag; --help/-help prints
// the table.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace projmark::trainer {

enum class FlagType { Int, Double, String, Switch };

struct FlagSpec {
  std::string name;  // with its dashes: "-numPos", "--seed"
  FlagType type;
  std::string defaultValue;  // "" = none (required or optional without default)
  std::string help;
  double min = -1e300, max = 1e300;
  std::vector<std::string> choices;  // for String, if not empty
};

class Flags {
 public:
  Flags(std::string program, std::string summary, std::vector<FlagSpec> specs);
  // Returns an exit code to return right away (0 after --help), or nullopt.
  std::optional<int> parse(int argc, char** argv);

  bool given(const std::string& name) const { return values_.count(name) > 0; }
  long long integer(const std::string& name) const;
  double real(const std::string& name) const;
  std::string text(const std::string& name) const;  // "" if not given and no default
  bool on(const std::string& name) const { return given(name); }
  std::string usage() const;

 private:
  const FlagSpec& spec(const std::string& name) const;
  std::string raw(const std::string& name) const;
  std::string program_, summary_;
  std::vector<FlagSpec> specs_;
  std::map<std::string, std::string> values_;
};

}  // namespace projmark::trainer
