// Names of enumerators for files, command lines and reports: one constexpr
// table per enum beside its declaration, one lookup each way. An unknown
// name is an InputError naming the file and field and listing the names
// allowed.
//
//   enum class BoostType { Discrete, Real, Logit, Gentle };
//   inline constexpr EnumNames<BoostType, 4> kBoostTypeNames{
//       "boost type", {{{BoostType::Discrete, "DAB"}, ..., {BoostType::Gentle, "GAB"}}}};
//   kBoostTypeNames.name(BoostType::Real)           // "RAB"
//   kBoostTypeNames.parse("GAB", file, "/params")    // BoostType::Gentle
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"

namespace projmark {

template <class E>
struct EnumName {
  E value;
  const char* name;
};

template <class E, std::size_t N>
struct EnumNames {
  const char* what;  // what the names name, for messages: "boost type"
  std::array<EnumName<E>, N> entries;

  // "?" only for a value missing from the table (a table out of step with
  // its enum; each table's test round-trips every enumerator).
  constexpr const char* name(E e) const {
    for (const EnumName<E>& x : entries)
      if (x.value == e) return x.name;
    return "?";
  }

  constexpr std::optional<E> find(std::string_view name) const {
    for (const EnumName<E>& x : entries)
      if (name == x.name) return x.value;
    return std::nullopt;
  }

  // Throws InputError "FILE: PATH: unknown WHAT "NAME"; expected one of a, b, c".
  E parse(std::string_view name, std::string_view file = {}, std::string_view path = {}) const {
    if (auto e = find(name)) return *e;
    throwInputError(file, path,
                    "unknown " + std::string(what) + " \"" + std::string(name) +
                        "\"; expected one of " + list());
  }

  std::string list() const {  // "a, b, c"
    std::string s;
    for (const EnumName<E>& x : entries) s += (s.empty() ? "" : ", ") + std::string(x.name);
    return s;
  }

  std::vector<std::string> names() const {
    std::vector<std::string> v;
    for (const EnumName<E>& x : entries) v.emplace_back(x.name);
    return v;
  }

  std::vector<E> values() const {
    std::vector<E> v;
    for (const EnumName<E>& x : entries) v.push_back(x.value);
    return v;
  }
};

}  // namespace projmark
