#include "core/json_reader.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace projmark {

namespace {

std::string formatNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string describeRange(NumberRange r) {
  std::string s;
  if (r.min) s += (r.exclusiveMin ? "> " : ">= ") + formatNumber(*r.min);
  if (r.max) s += (s.empty() ? "<= " : " and <= ") + formatNumber(*r.max);
  return s;
}

std::string escapePointerToken(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~')
      out += "~0";
    else if (c == '/')
      out += "~1";
    else
      out += c;
  }
  return out;
}

std::string shortValue(const nlohmann::json& j) {
  std::string s = j.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

}  // namespace

std::string jsonTypeName(const nlohmann::json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  if (j.is_object()) return "an object";
  return "a value";
}

JsonDocument JsonDocument::load(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throwInputError(file.string(), "", "cannot open file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse(text.str(), file.string());
}

JsonDocument JsonDocument::parse(std::string_view text, std::string name) {
  JsonDocument doc;
  doc.name_ = std::make_shared<const std::string>(std::move(name));
  try {
    doc.json_ = std::make_shared<const nlohmann::json>(nlohmann::json::parse(text));
  } catch (const nlohmann::json::parse_error& e) {
    // Translate the byte offset into line:column for people editing by hand.
    std::size_t line = 1, col = 1;
    for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    throwInputError(*doc.name_, "",
                    "invalid JSON at line " + std::to_string(line) + ", column " +
                        std::to_string(col) + " (" + e.what() + ")");
  } catch (const nlohmann::json::exception& e) {
    // The parser also throws out_of_range (406: a number like 1e6666 that
    // overflows a double) and others without a byte offset; they are still
    // the file's fault, not the program's (fuzz/regressions/*/number_overflow.json).
    throwInputError(*doc.name_, "", std::string("invalid JSON (") + e.what() + ")");
  }
  return doc;
}

JsonReader JsonDocument::root() const {
  return JsonReader(json_, name_, json_.get(), "");
}

JsonReader::JsonReader(std::shared_ptr<const nlohmann::json> doc,
                       std::shared_ptr<const std::string> file, const nlohmann::json* node,
                       std::string path)
    : doc_(std::move(doc)),
      file_(std::move(file)),
      node_(node),
      path_(std::move(path)),
      used_(std::make_shared<std::set<std::string>>()) {}

std::string JsonReader::where() const {
  return *file_ + ": " + (path_.empty() ? "/" : path_);
}

void JsonReader::fail(const std::string& what) const {
  throwInputError(*file_, path_.empty() ? "/" : path_, what);
}

void JsonReader::failAt(const std::string& key, const std::string& what) const {
  throwInputError(*file_, path_ + "/" + escapePointerToken(key), what);
}

bool JsonReader::has(const std::string& key) const {
  return node_->is_object() && node_->contains(key);
}

const nlohmann::json* JsonReader::get(const std::string& key) const {
  if (!node_->is_object()) fail("expected an object, got " + jsonTypeName(*node_));
  used_->insert(key);
  auto it = node_->find(key);
  if (it == node_->end() || it->is_null()) return nullptr;
  return &*it;
}

JsonReader JsonReader::child(const std::string& key, const nlohmann::json* node) const {
  return JsonReader(doc_, file_, node, path_ + "/" + escapePointerToken(key));
}

double JsonReader::checkRange(const std::string& key, double v, NumberRange r) const {
  bool ok = std::isfinite(v);
  if (r.min) ok = ok && (r.exclusiveMin ? v > *r.min : v >= *r.min);
  if (r.max) ok = ok && v <= *r.max;
  if (!ok) {
    std::string want = describeRange(r);
    failAt(key, "expected a finite number" + (want.empty() ? "" : " " + want) + ", got " +
                    formatNumber(v));
  }
  return v;
}

double JsonReader::number(const std::string& key, NumberRange range) const {
  const nlohmann::json* j = get(key);
  if (!j) failAt(key, "required field is missing (expected a number)");
  if (!j->is_number())
    failAt(key, "expected a number, got " + jsonTypeName(*j) + " " + shortValue(*j));
  return checkRange(key, j->get<double>(), range);
}

double JsonReader::number(const std::string& key, double def, NumberRange range) const {
  if (!get(key)) return def;
  return number(key, range);
}

std::int64_t JsonReader::integer(const std::string& key, NumberRange range) const {
  const nlohmann::json* j = get(key);
  if (!j) failAt(key, "required field is missing (expected an integer)");
  bool integral = j->is_number_integer() ||
                  (j->is_number_float() && std::floor(j->get<double>()) == j->get<double>() &&
                   std::abs(j->get<double>()) < 9.0e15);
  if (!integral) failAt(key, "expected an integer, got " + jsonTypeName(*j) + " " + shortValue(*j));
  double v =
      j->is_number_unsigned() ? static_cast<double>(j->get<std::uint64_t>()) : j->get<double>();
  checkRange(key, v, range);
  if (j->is_number_unsigned()) return static_cast<std::int64_t>(j->get<std::uint64_t>());
  return j->is_number_integer() ? j->get<std::int64_t>() : static_cast<std::int64_t>(v);
}

std::int64_t JsonReader::integer(const std::string& key, std::int64_t def,
                                 NumberRange range) const {
  if (!get(key)) return def;
  return integer(key, range);
}

bool JsonReader::boolean(const std::string& key) const {
  const nlohmann::json* j = get(key);
  if (!j) failAt(key, "required field is missing (expected true or false)");
  if (!j->is_boolean()) failAt(key, "expected true or false, got " + jsonTypeName(*j));
  return j->get<bool>();
}

bool JsonReader::boolean(const std::string& key, bool def) const {
  if (!get(key)) return def;
  return boolean(key);
}

std::string JsonReader::string(const std::string& key) const {
  const nlohmann::json* j = get(key);
  if (!j) failAt(key, "required field is missing (expected a string)");
  if (!j->is_string()) failAt(key, "expected a string, got " + jsonTypeName(*j));
  return j->get<std::string>();
}

std::string JsonReader::string(const std::string& key, const std::string& def) const {
  if (!get(key)) return def;
  return string(key);
}

std::string JsonReader::choice(const std::string& key, const std::vector<std::string>& allowed,
                               std::optional<std::string> def) const {
  std::string v;
  if (!get(key)) {
    if (def) return *def;
    v = string(key);  // throws "required"
  }
  v = string(key);
  for (const auto& a : allowed)
    if (a == v) return v;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + ("\"" + a + "\"");
  failAt(key, "expected one of " + list + ", got \"" + v + "\"");
}

std::vector<double> JsonReader::numbers(const std::string& key, std::size_t n,
                                        std::optional<std::vector<double>> def,
                                        NumberRange range) const {
  const nlohmann::json* j = get(key);
  if (!j) {
    if (def) return *def;
    failAt(key,
           "required field is missing (expected an array of " + std::to_string(n) + " numbers)");
  }
  if (!j->is_array() || j->size() != n)
    failAt(key, "expected an array of " + std::to_string(n) + " numbers, got " + jsonTypeName(*j) +
                    " " + shortValue(*j));
  std::vector<double> out;
  JsonReader arr = child(key, j);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& e = (*j)[i];
    if (!e.is_number()) arr.failAt(std::to_string(i), "expected a number, got " + jsonTypeName(e));
    out.push_back(arr.checkRange(std::to_string(i), e.get<double>(), range));
  }
  return out;
}

std::filesystem::path JsonReader::filePath(const std::string& key) const {
  std::filesystem::path p = string(key);
  if (p.empty()) failAt(key, "expected a file path, got an empty string");
  if (p.is_absolute()) return p;
  return std::filesystem::path(*file_).parent_path() / p;
}

std::optional<std::filesystem::path> JsonReader::filePath(const std::string& key,
                                                          std::nullptr_t) const {
  if (!get(key)) return std::nullopt;
  return filePath(key);
}

JsonReader JsonReader::member(const std::string& key) const {
  const nlohmann::json* j = get(key);
  if (!j) failAt(key, "required field is missing");
  return child(key, j);
}

std::optional<JsonReader> JsonReader::optionalMember(const std::string& key) const {
  const nlohmann::json* j = get(key);
  if (!j) return std::nullopt;
  return child(key, j);
}

JsonReader JsonReader::object(const std::string& key) const {
  const nlohmann::json* j = get(key);
  if (!j) failAt(key, "required field is missing (expected an object)");
  if (!j->is_object()) failAt(key, "expected an object, got " + jsonTypeName(*j));
  return child(key, j);
}

std::optional<JsonReader> JsonReader::optionalObject(const std::string& key) const {
  if (!get(key)) return std::nullopt;
  return object(key);
}

JsonReader JsonReader::array(const std::string& key) const {
  const nlohmann::json* j = get(key);
  if (!j) failAt(key, "required field is missing (expected an array)");
  if (!j->is_array()) failAt(key, "expected an array, got " + jsonTypeName(*j));
  return child(key, j);
}

std::optional<JsonReader> JsonReader::optionalArray(const std::string& key) const {
  if (!get(key)) return std::nullopt;
  return array(key);
}

std::size_t JsonReader::size() const {
  if (!node_->is_array()) fail("expected an array, got " + jsonTypeName(*node_));
  return node_->size();
}

JsonReader JsonReader::operator[](std::size_t i) const {
  if (i >= size()) fail("index " + std::to_string(i) + " out of range");
  return JsonReader(doc_, file_, &(*node_)[i], path_ + "/" + std::to_string(i));
}

double JsonReader::asNumber(NumberRange range) const {
  if (!node_->is_number()) fail("expected a number, got " + jsonTypeName(*node_));
  double v = node_->get<double>();
  bool ok = std::isfinite(v) &&
            (!range.min || (range.exclusiveMin ? v > *range.min : v >= *range.min)) &&
            (!range.max || v <= *range.max);
  if (!ok) fail("expected a finite number " + describeRange(range) + ", got " + formatNumber(v));
  return v;
}

std::string JsonReader::asString() const {
  if (!node_->is_string()) fail("expected a string, got " + jsonTypeName(*node_));
  return node_->get<std::string>();
}

void JsonReader::markUsed(const std::string& key) const {
  used_->insert(key);
}

void JsonReader::finish() const {
  if (!node_->is_object()) return;
  for (auto it = node_->begin(); it != node_->end(); ++it) {
    if (!used_->count(it.key())) {
      std::string known;
      for (const auto& k : *used_) known += (known.empty() ? "" : ", ") + k;
      failAt(it.key(), "unknown field" +
                           (known.empty() ? std::string() : " (known fields here: " + known + ")"));
    }
  }
}

}  // namespace projmark
