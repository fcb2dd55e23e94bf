#include "service/config/pipeline_config_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <vector>

#include "drivers/file_read.hpp"

namespace splatmap {
namespace {

constexpr std::string_view kFileHeader =
    "# splatmap SLAM pipeline configuration (PipelineConfig, core/pipeline/slam_pipeline.hpp).\n"
    "# Written by format_pipeline_config() (service/config/pipeline_config_file.hpp). Keys that a\n"
    "# file leaves out keep their defaults, so a file may list only the values it changes.\n";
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

// Field-type dispatch is by template (no per-type overloads: an overload of a type that no field
// uses any more would be an unused function).
template <class T>
std::string value_text(T value) {
  if constexpr (std::is_same_v<T, bool>) {
    return value ? "true" : "false";
  } else {
    return number_text(value);
  }
}

// ---- Text to values. YAML 1.2 core schema spellings; quoted strings are not numbers.

/// How a node that is not what was expected shows in a message.
std::string describe(const YAML::Node& node) {
  if (node.IsMap()) return "a map";
  if (node.IsSequence()) return "a list";
  if (!node.IsScalar()) return "no value";
  if (node.Tag() == "!") return "the quoted string '" + node.Scalar() + "'";
  return "'" + node.Scalar() + "'";
}

template <class T>
const char* expected_name() {
  if constexpr (std::is_same_v<T, bool>) {
    return "true or false";
  } else if constexpr (std::is_unsigned_v<T>) {
    return "a non-negative integer";
  } else if constexpr (std::is_integral_v<T>) {
    return "an integer";
  } else {
    return "a number";
  }
}

/// `s` is one of `spellings` (YAML's .inf and .nan come in three cases).
template <size_t N>
bool is_one_of(std::string_view s, const std::array<std::string_view, N>& spellings) {
  return std::find(spellings.begin(), spellings.end(), s) != spellings.end();
}
constexpr std::array<std::string_view, 3> kTrue = {"true", "True", "TRUE"};
constexpr std::array<std::string_view, 3> kFalse = {"false", "False", "FALSE"};
constexpr std::array<std::string_view, 3> kInf = {".inf", ".Inf", ".INF"};  // after a sign
constexpr std::array<std::string_view, 3> kNan = {".nan", ".NaN", ".NAN"};

// Conversions return std::errc(): ok, invalid_argument: not that type, result_out_of_range.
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

template <class T>
std::errc read_scalar(const std::string& s, T& out) {
  if constexpr (std::is_same_v<T, bool>) {
    if (!is_one_of(s, kTrue) && !is_one_of(s, kFalse)) return std::errc::invalid_argument;
    out = is_one_of(s, kTrue);
    return std::errc();
  } else {
    return read_number(std::string_view(s), out);
  }
}

/// Converts `node` into `out`; an error names `key` and the expected type.
template <class T>
Status read_field(const std::string& key, const YAML::Node& node, T& out) {
  T value{};
  const std::errc ec = node.IsScalar() && node.Tag() != "!" ? read_scalar(node.Scalar(), value)
                                                            : std::errc::invalid_argument;
  if (ec == std::errc::result_out_of_range) {
    return parse_error(key + ": " + describe(node) + " is out of range");
  }
  if (ec != std::errc()) {
    return parse_error(key + ": expected " + expected_name<T>() + ", got " + describe(node));
  }
  out = value;
  return std::nullopt;
}

// ---- The key tree: field names and the sections (dotted prefixes) that hold them.

struct KeyTree {
  std::set<std::string> fields;
  std::set<std::string> sections;
};

const KeyTree& key_tree() {
  static const KeyTree tree = [] {
    KeyTree t;
    const PipelineConfig c;
    visit_pipeline_config_fields(c, [&t](std::string_view name, const auto&, const char*) {
      t.fields.emplace(name);
      for (size_t dot = name.find('.'); dot != std::string_view::npos;
           dot = name.find('.', dot + 1)) {
        t.sections.emplace(name.substr(0, dot));
      }
    });
    return t;
  }();
  return tree;
}

std::string unknown_key(const std::string& key) {
  for (const UnlistedConfigField& f : kUnlistedConfigFields) {
    if (key == f.name) {
      return "unknown key " + key + " (not read from the file: " + std::string(f.reason) + ")";
    }
  }
  return "unknown key " + key;
}

std::string where(const std::string& section) {
  return section.empty() ? std::string("the top level") : section;
}

/// Collects the field nodes of `node` (the section `section`, "" = top level) into `leaves`.
Status collect_leaves(const YAML::Node& node, const std::string& section,
                      std::map<std::string, YAML::Node>& leaves, std::set<std::string>& seen) {
  if (node.IsNull()) return std::nullopt;  // an empty section
  if (!node.IsMap()) {
    return parse_error(where(section) + ": expected a map of keys, got " + describe(node));
  }
  const KeyTree& tree = key_tree();
  for (const auto& item : node) {
    if (!item.first.IsScalar()) return parse_error(where(section) + ": keys must be plain names");
    const std::string key = (section.empty() ? "" : section + ".") + item.first.Scalar();
    if (!seen.insert(key).second) return parse_error("duplicate key " + key);
    if (tree.fields.count(key)) {
      leaves.emplace(key, item.second);
    } else if (tree.sections.count(key)) {
      if (Status s = collect_leaves(item.second, key, leaves, seen)) return s;
    } else {
      return parse_error(unknown_key(key));
    }
  }
  return std::nullopt;
}

Status apply_leaves(const std::map<std::string, YAML::Node>& leaves, PipelineConfig& config) {
  Status status;
  visit_pipeline_config_fields(config, [&](std::string_view name, auto& field, const char*) {
    if (status) return;
    const auto it = leaves.find(std::string(name));
    if (it != leaves.end()) status = read_field(it->first, it->second, field);
  });
  return status;
}

// ---- Printing.

struct Line {
  std::string text;  // indented "key: value" or "section:"
  std::string doc;   // empty for section lines
};

/// Appends the lines of one field, opening the sections it needs after `open` (updated).
void add_field_lines(std::string_view name, std::string value, const char* doc,
                     std::vector<std::string>& open, std::vector<Line>& lines) {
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
  lines.push_back({indent + parts.back() + ": " + std::move(value), doc});
}

std::string render(const std::vector<Line>& lines) {
  size_t column = 0;
  for (const Line& l : lines) {
    if (!l.doc.empty()) column = std::max(column, std::min(l.text.size() + 2, kMaxAlignColumn));
  }
  std::string out(kFileHeader);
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

}  // namespace

Result<PipelineConfig> parse_pipeline_config(const std::string& yaml_text, PipelineConfig base) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    if (e.mark.is_null()) return parse_error("YAML error: " + e.msg);
    return parse_error("YAML syntax error at line " + std::to_string(e.mark.line + 1) +
                       ", column " + std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  std::map<std::string, YAML::Node> leaves;
  std::set<std::string> seen;
  if (Status s = collect_leaves(root, "", leaves, seen)) return *s;
  if (Status s = apply_leaves(leaves, base)) return *s;
  if (Status s = base.validate()) return *s;
  return base;
}

Result<PipelineConfig> load_pipeline_config_file(const std::filesystem::path& path) {
  Result<std::string> text = read_file_text(path);  // its errors name the path
  if (!text) return text.error();
  Result<PipelineConfig> config = parse_pipeline_config(*text);
  if (!config) return Error{config.error().code, path.string() + ": " + config.error().detail};
  return config;
}

std::string format_pipeline_config(const PipelineConfig& config) {
  std::vector<Line> lines;
  std::vector<std::string> open;
  visit_pipeline_config_fields(config,
                               [&](std::string_view name, const auto& field, const char* doc) {
                                 add_field_lines(name, value_text(field), doc, open, lines);
                               });
  return render(lines);
}

}  // namespace splatmap
