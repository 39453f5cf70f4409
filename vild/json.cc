#include "vild/json.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "vild/error.h"

namespace vild {

bool Json::as_bool() const {
  VILD_CHECK(is_bool(), "JSON value is not a boolean");
  return std::get<bool>(v_);
}
double Json::as_number() const {
  VILD_CHECK(is_number(), "JSON value is not a number");
  return std::get<double>(v_);
}
int64_t Json::as_int() const { return static_cast<int64_t>(std::llround(as_number())); }
const std::string& Json::as_string() const {
  VILD_CHECK(is_string(), "JSON value is not a string");
  return std::get<std::string>(v_);
}
const Json::Array& Json::as_array() const {
  VILD_CHECK(is_array(), "JSON value is not an array");
  return std::get<Array>(v_);
}
Json::Array& Json::as_array() {
  VILD_CHECK(is_array(), "JSON value is not an array");
  return std::get<Array>(v_);
}
const Json::Object& Json::as_object() const {
  VILD_CHECK(is_object(), "JSON value is not an object");
  return std::get<Object>(v_);
}

Json& Json::set(const std::string& key, Json value) {
  if (is_null()) v_ = Object{};
  VILD_CHECK(is_object(), "JSON set('", key, "') on a non-object");
  auto& o = std::get<Object>(v_);
  for (auto& [k, v] : o)
    if (k == key) {
      v = std::move(value);
      return *this;
    }
  o.emplace_back(key, std::move(value));
  return *this;
}

bool Json::contains(const std::string& key) const {
  if (!is_object()) return false;
  for (const auto& [k, v] : std::get<Object>(v_))
    if (k == key) return true;
  return false;
}

const Json& Json::at(const std::string& key) const {
  VILD_CHECK(is_object(), "JSON at('", key, "') on a non-object");
  for (const auto& [k, v] : std::get<Object>(v_))
    if (k == key) return v;
  throw Error("JSON object has no key '" + key + "'");
}

const Json& Json::get(const std::string& key, const Json& fallback) const {
  if (!is_object()) return fallback;
  for (const auto& [k, v] : std::get<Object>(v_))
    if (k == key) return v;
  return fallback;
}

Json& Json::push(Json value) {
  if (is_null()) v_ = Array{};
  VILD_CHECK(is_array(), "JSON push on a non-array");
  std::get<Array>(v_).push_back(std::move(value));
  return *this;
}

namespace {

void escape_to(std::string& out, const std::string& s) {
  out += '"';
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", c);
          out += buf;
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  out += '"';
}

void newline(std::string& out, int indent, int depth) {
  if (indent < 0) return;
  out += '\n';
  out.append(static_cast<size_t>(indent * depth), ' ');
}

}  // namespace

void Json::dump_to(std::string& out, int indent, int depth) const {
  if (is_null()) {
    out += "null";
  } else if (is_bool()) {
    out += std::get<bool>(v_) ? "true" : "false";
  } else if (is_number()) {
    const double x = std::get<double>(v_);
    if (!std::isfinite(x)) {
      out += "null";
    } else if (x == std::floor(x) && std::abs(x) < 1e15) {
      out += std::to_string(static_cast<int64_t>(x));
    } else {
      char buf[32];
      std::snprintf(buf, sizeof(buf), "%.10g", x);
      out += buf;
    }
  } else if (is_string()) {
    escape_to(out, std::get<std::string>(v_));
  } else if (is_array()) {
    const auto& a = std::get<Array>(v_);
    out += '[';
    for (size_t i = 0; i < a.size(); ++i) {
      if (i) out += indent < 0 ? ", " : ",";
      newline(out, indent, depth + 1);
      a[i].dump_to(out, indent, depth + 1);
    }
    if (!a.empty()) newline(out, indent, depth);
    out += ']';
  } else {
    const auto& o = std::get<Object>(v_);
    out += '{';
    for (size_t i = 0; i < o.size(); ++i) {
      if (i) out += indent < 0 ? ", " : ",";
      newline(out, indent, depth + 1);
      escape_to(out, o[i].first);
      out += ": ";
      o[i].second.dump_to(out, indent, depth + 1);
    }
    if (!o.empty()) newline(out, indent, depth);
    out += '}';
  }
}

std::string Json::dump(int indent) const {
  std::string out;
  dump_to(out, indent, 0);
  return out;
}

namespace {

struct Parser {
  const std::string& s;
  size_t i = 0;
  [[noreturn]] void fail(const std::string& what) const {
    throw Error("invalid JSON at offset " + std::to_string(i) + ": " + what);
  }
  void ws() {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\n' || s[i] == '\t' || s[i] == '\r')) ++i;
  }
  bool eat(char c) {
    ws();
    if (i < s.size() && s[i] == c) {
      ++i;
      return true;
    }
    return false;
  }
  std::string str() {
    if (!eat('"')) fail("expected a string");
    std::string out;
    while (i < s.size() && s[i] != '"') {
      char c = s[i++];
      if (c == '\\') {
        if (i >= s.size()) fail("unterminated escape");
        char e = s[i++];
        switch (e) {
          case 'n': out += '\n'; break;
          case 't': out += '\t'; break;
          case 'r': out += '\r'; break;
          case 'b': out += '\b'; break;
          case 'f': out += '\f'; break;
          case 'u': {
            if (i + 4 > s.size()) fail("short \\u escape");
            const unsigned cp = static_cast<unsigned>(std::stoul(s.substr(i, 4), nullptr, 16));
            i += 4;
            if (cp < 0x80) {
              out += static_cast<char>(cp);
            } else if (cp < 0x800) {
              out += static_cast<char>(0xC0 | (cp >> 6));
              out += static_cast<char>(0x80 | (cp & 0x3F));
            } else {
              out += static_cast<char>(0xE0 | (cp >> 12));
              out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
              out += static_cast<char>(0x80 | (cp & 0x3F));
            }
            break;
          }
          default: out += e;
        }
      } else {
        out += c;
      }
    }
    if (i >= s.size()) fail("unterminated string");
    ++i;
    return out;
  }
  Json value() {
    ws();
    if (i >= s.size()) fail("unexpected end");
    const char c = s[i];
    if (c == '{') {
      ++i;
      Json o = Json::object();
      if (eat('}')) return o;
      do {
        ws();
        std::string k = str();
        if (!eat(':')) fail("expected ':'");
        o.set(k, value());
      } while (eat(','));
      if (!eat('}')) fail("expected '}'");
      return o;
    }
    if (c == '[') {
      ++i;
      Json a = Json::array();
      if (eat(']')) return a;
      do a.push(value());
      while (eat(','));
      if (!eat(']')) fail("expected ']'");
      return a;
    }
    if (c == '"') return Json(str());
    if (s.compare(i, 4, "true") == 0) return i += 4, Json(true);
    if (s.compare(i, 5, "false") == 0) return i += 5, Json(false);
    if (s.compare(i, 4, "null") == 0) return i += 4, Json();
    size_t used = 0;
    double x = 0;
    try {
      x = std::stod(s.substr(i, 64), &used);
    } catch (...) {
      fail("unexpected character");
    }
    i += used;
    return Json(x);
  }
};

}  // namespace

Json Json::parse(const std::string& text) {
  Parser p{text};
  Json v = p.value();
  p.ws();
  if (p.i != text.size()) p.fail("trailing characters");
  return v;
}

Json read_json_file(const std::string& path) {
  std::ifstream f(path);
  VILD_CHECK(f.good(), "cannot open JSON file '", path, "'");
  std::stringstream ss;
  ss << f.rdbuf();
  try {
    return Json::parse(ss.str());
  } catch (const Error& e) {
    throw Error(path + ": " + e.what());
  }
}

}  // namespace vild
