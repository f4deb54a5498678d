// Reading JSON specs with errors that name the file and the JSON path.
//
// A JsonReader is a view of one node of a parsed document. Reading a key marks
// it as used; finish() on an object throws for every key nobody read, so a
// misspelled field is an error, not a silently ignored default (pbrt's
// ReportUnused). Typed getters check type and range and say what was expected:
//
//   auto doc = JsonDocument::load("scenes/plate.json");
//   JsonReader cam = doc.root().object("camera");
//   double f = cam.number("focal_length_mm", 16.0, {.min = 1e-3});  // mm
//   cam.finish();
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace projmark {

struct NumberRange {
  std::optional<double> min;  // inclusive
  std::optional<double> max;  // inclusive
  bool exclusiveMin = false;  // min is exclusive (for "> 0")
};

class JsonReader;

// Owns a parsed document and the name it was read from.
class JsonDocument {
 public:
  // Parses `file`; throws InputError naming the file (and line/column) on failure.
  static JsonDocument load(const std::filesystem::path& file);
  // Parses text already in memory; `name` is used in error messages.
  static JsonDocument parse(std::string_view text, std::string name);

  JsonReader root() const;
  const std::string& name() const { return *name_; }
  const nlohmann::json& json() const { return *json_; }

 private:
  std::shared_ptr<const nlohmann::json> json_;
  std::shared_ptr<const std::string> name_;
};

class JsonReader {
 public:
  JsonReader(std::shared_ptr<const nlohmann::json> doc, std::shared_ptr<const std::string> file,
             const nlohmann::json* node, std::string path);

  const std::string& path() const { return path_; }  // JSON pointer, "" for the root
  const std::string& file() const { return *file_; }
  const nlohmann::json& json() const { return *node_; }
  std::string where() const;  // "FILE: /json/path"

  bool isObject() const { return node_->is_object(); }
  bool isArray() const { return node_->is_array(); }
  bool isString() const { return node_->is_string(); }
  bool isNumber() const { return node_->is_number(); }
  bool has(const std::string& key) const;

  // Throws InputError "FILE: PATH: what".
  [[noreturn]] void fail(const std::string& what) const;
  [[noreturn]] void failAt(const std::string& key, const std::string& what) const;

  // Object members. Each marks `key` used. Without a default the key is required.
  double number(const std::string& key, NumberRange range = {}) const;
  double number(const std::string& key, double def, NumberRange range = {}) const;
  std::int64_t integer(const std::string& key, NumberRange range = {}) const;
  std::int64_t integer(const std::string& key, std::int64_t def, NumberRange range = {}) const;
  bool boolean(const std::string& key) const;
  bool boolean(const std::string& key, bool def) const;
  std::string string(const std::string& key) const;
  std::string string(const std::string& key, const std::string& def) const;
  // A string that must be one of `allowed`.
  std::string choice(const std::string& key, const std::vector<std::string>& allowed,
                     std::optional<std::string> def = std::nullopt) const;
  // A fixed-length numeric array, e.g. a 3-vector.
  std::vector<double> numbers(const std::string& key, std::size_t n,
                              std::optional<std::vector<double>> def = std::nullopt,
                              NumberRange range = {}) const;
  // A path relative to the directory of this document (absolute paths kept).
  std::filesystem::path filePath(const std::string& key) const;
  std::optional<std::filesystem::path> filePath(const std::string& key, std::nullptr_t) const;

  JsonReader object(const std::string& key) const;  // required object
  std::optional<JsonReader> optionalObject(const std::string& key) const;
  JsonReader array(const std::string& key) const;  // required array
  std::optional<JsonReader> optionalArray(const std::string& key) const;
  JsonReader member(const std::string& key) const;  // any type, required
  std::optional<JsonReader> optionalMember(const std::string& key) const;

  // Array elements.
  std::size_t size() const;
  JsonReader operator[](std::size_t i) const;

  // The value of this node itself.
  double asNumber(NumberRange range = {}) const;
  std::string asString() const;

  // Marks a key used without reading it (for keys handled elsewhere).
  void markUsed(const std::string& key) const;
  // Throws for the first key of this object nobody read ("unknown field").
  void finish() const;

 private:
  const nlohmann::json* get(const std::string& key) const;  // marks used, may be null
  JsonReader child(const std::string& key, const nlohmann::json* node) const;
  double checkRange(const std::string& key, double v, NumberRange range) const;

  std::shared_ptr<const nlohmann::json> doc_;
  std::shared_ptr<const std::string> file_;
  const nlohmann::json* node_;
  std::string path_;
  std::shared_ptr<std::set<std::string>> used_;
};

std::string jsonTypeName(const nlohmann::json& j);

}  // namespace projmark
