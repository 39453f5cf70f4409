// vild/json.h: a small JSON value with a writer and a strict parser (torch-free).
// Used for `--json` output, summary.json and experiment files.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <variant>
#include <vector>

namespace vild {

class Json {
 public:
  using Array = std::vector<Json>;
  using Object = std::vector<std::pair<std::string, Json>>;  // keeps insertion order

  Json() = default;  // null
  Json(std::nullptr_t) {}
  Json(bool b) : v_(b) {}
  Json(int x) : v_(static_cast<double>(x)) {}
  Json(int64_t x) : v_(static_cast<double>(x)) {}
  Json(uint64_t x) : v_(static_cast<double>(x)) {}
  Json(double x) : v_(x) {}
  Json(const char* s) : v_(std::string(s)) {}
  Json(std::string s) : v_(std::move(s)) {}
  Json(Array a) : v_(std::move(a)) {}
  Json(Object o) : v_(std::move(o)) {}
  static Json object() { return Json(Object{}); }
  static Json array() { return Json(Array{}); }
  template <typename T>
  static Json array_of(const std::vector<T>& xs) {
    Array a;
    for (const auto& x : xs) a.emplace_back(x);
    return Json(std::move(a));
  }

  bool is_null() const { return std::holds_alternative<std::monostate>(v_); }
  bool is_bool() const { return std::holds_alternative<bool>(v_); }
  bool is_number() const { return std::holds_alternative<double>(v_); }
  bool is_string() const { return std::holds_alternative<std::string>(v_); }
  bool is_array() const { return std::holds_alternative<Array>(v_); }
  bool is_object() const { return std::holds_alternative<Object>(v_); }

  bool as_bool() const;
  double as_number() const;
  int64_t as_int() const;
  const std::string& as_string() const;
  const Array& as_array() const;
  Array& as_array();
  const Object& as_object() const;

  /// object access: set (replaces an existing key) and get (throws naming the key if absent)
  Json& set(const std::string& key, Json value);
  const Json& at(const std::string& key) const;
  bool contains(const std::string& key) const;
  /// get with a fallback when the key is absent
  const Json& get(const std::string& key, const Json& fallback) const;
  /// array append
  Json& push(Json value);

  /// serialise; indent < 0 gives one line. Non-finite numbers are written as null.
  std::string dump(int indent = -1) const;
  /// parse a JSON text; throws vild::Error with the position of the problem
  static Json parse(const std::string& text);

 private:
  void dump_to(std::string& out, int indent, int depth) const;
  std::variant<std::monostate, bool, double, std::string, Array, Object> v_;
};

/// read and parse a JSON file (errors name the file)
Json read_json_file(const std::string& path);

}  // namespace vild
