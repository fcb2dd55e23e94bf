#include "service/config/yaml_fields.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

namespace splatmap {
namespace {

constexpr int kIndentPerLevel = 2;      // spaces per nesting level of the printed YAML
constexpr size_t kMaxAlignColumn = 48;  // doc comments are aligned up to this column

Error parse_error(std::string detail) { return Error{ErrorCode::kParseError, std::move(detail)}; }

// ---- Values to text: shortest text that reads back to the same value.

template <class T>
std::string number_text(T value) {
  if constexpr (std::is_floating_point_v<T>) {
    if (std::isnan(value)) return ".nan";
    if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  }
  std::array<char, 64> buf{};
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  SPLATMAP_CHECK(ec == std::errc(), "number_text: buffer too small");
  std::string text(buf.data(), end);
  if (!std::is_floating_point_v<T>) return text;
  const size_t e = text.find('e');
  if (e == std::string::npos) return text.find('.') == std::string::npos ? text + ".0" : text;
  const size_t digits = e + 2;  // after "e-" or "e+": drop the exponent's leading zeros
  const size_t nonzero = text.find_first_not_of('0', digits);
  text.erase(digits, std::min(nonzero, text.size() - 1) - digits);
  // A mantissa with a dot and a signed exponent ("1.0e-5") is a float for YAML 1.1 readers too.
  return text.find('.') < e ? text : text.insert(e, ".0");
}

// ---- Text to values.

/// `s` is one of `spellings` (YAML's .inf and .nan come in three cases).
template <size_t N>
bool is_one_of(std::string_view s, const std::array<std::string_view, N>& spellings) {
  return std::find(spellings.begin(), spellings.end(), s) != spellings.end();
}
constexpr std::array<std::string_view, 3> kTrue = {"true", "True", "TRUE"};
constexpr std::array<std::string_view, 3> kFalse = {"false", "False", "FALSE"};
constexpr std::array<std::string_view, 3> kInf = {".inf", ".Inf", ".INF"};  // after a sign
constexpr std::array<std::string_view, 3> kNan = {".nan", ".NaN", ".NAN"};

template <class T>
std::errc read_number(std::string_view s, T& out) {
  if (s.size() > 1 && s[0] == '+' && s[1] != '-' && s[1] != '+') s.remove_prefix(1);
  if constexpr (std::is_floating_point_v<T>) {
    const bool negative = !s.empty() && s.front() == '-';
    if (is_one_of(negative ? s.substr(1) : s, kInf)) {
      out = (negative ? -1 : 1) * std::numeric_limits<T>::infinity();
      return std::errc();
    }
    if (is_one_of(s, kNan)) {
      out = std::numeric_limits<T>::quiet_NaN();
      return std::errc();
    }
    if (s.find_first_not_of("0123456789+-.eE") != std::string_view::npos) {
      return std::errc::invalid_argument;  // from_chars would also take "inf", "nan", hex
    }
  }
  T value{};
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec == std::errc() && end != s.data() + s.size()) return std::errc::invalid_argument;
  if (ec == std::errc()) out = value;
  return ec;
}

ConfigNode to_config_node(const YAML::Node& node) {
  if (node.IsMap()) return {ConfigNode::Kind::kMap, ""};
  if (node.IsSequence()) return {ConfigNode::Kind::kList, ""};
  if (!node.IsScalar()) return {ConfigNode::Kind::kNull, ""};
  // yaml-cpp tags plain scalars "?" and quoted ones "!".
  return {node.Tag() == "!" ? ConfigNode::Kind::kQuoted : ConfigNode::Kind::kPlain, node.Scalar()};
}

// ---- The key tree: field names and the sections (dotted prefixes) that hold them.

std::string unknown_key(const std::string& key, const ConfigKeys& keys) {
  for (const UnlistedConfigFields& list : keys.unlisted) {
    for (const UnlistedConfigField& f : list.fields) {
      if (key.size() == list.prefix.size() + f.name.size() && key.starts_with(list.prefix) &&
          key.ends_with(f.name)) {
        return "unknown key " + key + " (not read from the file: " + std::string(f.reason) + ")";
      }
    }
  }
  return "unknown key " + key;
}

std::string where(const std::string& section) {
  return section.empty() ? std::string("the top level") : section;
}

/// Collects the field nodes of `node` (the section `section`, "" = top level) into `leaves`.
Status collect_leaves(const YAML::Node& node, const std::string& section, const ConfigKeys& keys,
                      std::map<std::string, ConfigNode>& leaves, std::set<std::string>& seen) {
  if (node.IsNull()) return std::nullopt;  // an empty section
  if (!node.IsMap()) {
    return parse_error(where(section) + ": expected a map of keys, got " +
                       describe_config_node(to_config_node(node)));
  }
  for (const auto& item : node) {
    if (!item.first.IsScalar()) return parse_error(where(section) + ": keys must be plain names");
    const std::string key = (section.empty() ? "" : section + ".") + item.first.Scalar();
    if (!seen.insert(key).second) return parse_error("duplicate key " + key);
    if (keys.fields.count(key)) {
      leaves.emplace(key, to_config_node(item.second));
    } else if (keys.sections.count(key)) {
      if (Status s = collect_leaves(item.second, key, keys, leaves, seen)) return s;
    } else {
      return parse_error(unknown_key(key, keys));
    }
  }
  return std::nullopt;
}

// ---- Printing.

struct Line {
  std::string text;  // indented "key: value" or "section:"
  std::string doc;   // empty for section lines
};

/// Appends the lines of one field, opening the sections it needs after `open` (updated).
void add_field_lines(const ConfigLine& field, std::vector<std::string>& open,
                     std::vector<Line>& lines) {
  const std::string_view name = field.name;
  std::vector<std::string> parts;
  for (size_t start = 0;;) {
    const size_t dot = name.find('.', start);
    parts.emplace_back(name.substr(start, dot - start));
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }
  size_t common = 0;
  while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common]) {
    ++common;
  }
  open.resize(common);
  if (common == 0 && !lines.empty() && (parts.size() > 1 || lines.back().text.front() == ' ')) {
    lines.push_back({"", ""});  // blank line before each top-level group
  }
  for (size_t i = common; i + 1 < parts.size(); ++i) {
    lines.push_back({std::string(i * kIndentPerLevel, ' ') + parts[i] + ":", ""});
    open.push_back(parts[i]);
  }
  const std::string indent((parts.size() - 1) * kIndentPerLevel, ' ');
  lines.push_back({indent + parts.back() + ": " + field.value, field.doc});
}

}  // namespace

std::errc read_config_bool(std::string_view text, bool& out) {
  if (!is_one_of(text, kTrue) && !is_one_of(text, kFalse)) return std::errc::invalid_argument;
  out = is_one_of(text, kTrue);
  return std::errc();
}

std::errc read_config_number(std::string_view text, int& out) { return read_number(text, out); }
std::errc read_config_number(std::string_view text, uint32_t& out) {
  return read_number(text, out);
}
std::errc read_config_number(std::string_view text, int64_t& out) { return read_number(text, out); }
std::errc read_config_number(std::string_view text, uint64_t& out) {
  return read_number(text, out);
}
std::errc read_config_number(std::string_view text, float& out) { return read_number(text, out); }
std::errc read_config_number(std::string_view text, double& out) { return read_number(text, out); }

std::string number_config_text(int64_t value) { return number_text(value); }
std::string number_config_text(uint64_t value) { return number_text(value); }
std::string number_config_text(float value) { return number_text(value); }
std::string number_config_text(double value) { return number_text(value); }

std::string quoted_config_text(std::string_view text) {
  std::string out = "\"";
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20 || c == 0x7f) {
      constexpr std::string_view kHex = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xf];
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string describe_config_node(const ConfigNode& node) {
  switch (node.kind) {
    case ConfigNode::Kind::kMap:
      return "a map";
    case ConfigNode::Kind::kList:
      return "a list";
    case ConfigNode::Kind::kNull:
      return "no value";
    case ConfigNode::Kind::kQuoted:
      return "the quoted string '" + node.text + "'";
    case ConfigNode::Kind::kPlain:
      break;
  }
  return "'" + node.text + "'";
}

Result<std::map<std::string, ConfigNode>> read_config_nodes(const std::string& yaml_text,
                                                            const ConfigKeys& keys) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    if (e.mark.is_null()) return parse_error("YAML error: " + e.msg);
    return parse_error("YAML syntax error at line " + std::to_string(e.mark.line + 1) +
                       ", column " + std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  std::map<std::string, ConfigNode> leaves;
  std::set<std::string> seen;
  if (Status s = collect_leaves(root, "", keys, leaves, seen)) return *s;
  return leaves;
}

std::string render_config(std::string_view header, const std::vector<ConfigLine>& fields) {
  std::vector<Line> lines;
  std::vector<std::string> open;
  for (const ConfigLine& field : fields) add_field_lines(field, open, lines);
  size_t column = 0;
  for (const Line& l : lines) {
    if (!l.doc.empty()) column = std::max(column, std::min(l.text.size() + 2, kMaxAlignColumn));
  }
  std::string out(header);
  out += '\n';
  for (const Line& l : lines) {
    out += l.text;
    if (!l.doc.empty()) {
      out.append(l.text.size() + 2 <= column ? column - l.text.size() : 2, ' ');
      out += "# " + l.doc;
    }
    out += '\n';
  }
  return out;
}

}  // namespace splatmap
