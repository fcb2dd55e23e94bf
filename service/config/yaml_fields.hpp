#pragma once
// The one YAML loading mechanism of the service's configuration files. A config struct is
// described by a field table: a function template that calls v(dotted_name, field, doc) for every
// field (visit_pipeline_config_fields, visit_daemon_config_fields). Parsing and printing both walk
// that table, so the file format can never drift from the struct:
//   parse_config_fields():  YAML text -> the table's fields (unknown, duplicate and mistyped keys
//                           are named in the error)
//   format_config_fields(): the table's fields -> YAML text with each field's doc comment, which
//                           parses back to the same values exactly
// Field types: bool, int, uint32_t, int64_t, uint64_t, float, double, std::string,
// std::optional<double> (null = unset) and enums that have a `config_enum_names(E)` overload
// (found by argument-dependent lookup) returning pairs of (value, name).

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

#include "core/common/status.hpp"

namespace splatmap {

/// Fields of the structs that the file does not hold, each with the reason.
struct UnlistedConfigField {
  std::string_view name;
  std::string_view reason;
};

/// A list of unlisted fields whose names are relative to `prefix` ("" or "pipeline.").
struct UnlistedConfigFields {
  std::string_view prefix;
  std::span<const UnlistedConfigField> fields;
};

/// One field's value as the YAML parser saw it.
struct ConfigNode {
  enum class Kind : uint8_t { kPlain, kQuoted, kNull, kMap, kList };
  Kind kind = Kind::kNull;
  std::string text;  ///< the scalar's text (kPlain, kQuoted)
};

/// The dotted names of a table's fields and of the sections that hold them.
struct ConfigKeys {
  std::set<std::string> fields;
  std::set<std::string> sections;
  std::vector<UnlistedConfigFields> unlisted;
};

/// Parses YAML text and returns the nodes of the fields it holds, by dotted name. Errors
/// (kParseError): YAML syntax (line and column), "unknown key a.b" (with the reason for an
/// unlisted field), "duplicate key a.b", "a: expected a map of keys, got '5'".
Result<std::map<std::string, ConfigNode>> read_config_nodes(const std::string& yaml_text,
                                                            const ConfigKeys& keys);

/// One printed field: its dotted name, its value as YAML text, its doc comment.
struct ConfigLine {
  std::string name;
  std::string value;
  std::string doc;
};

/// The file text: `header` (comment lines), then the fields nested by section with aligned docs.
std::string render_config(std::string_view header, const std::vector<ConfigLine>& lines);

/// How a node that is not what was expected shows in a message ("'fast'", "a map", ...).
std::string describe_config_node(const ConfigNode& node);

// ---- Scalars. Text -> value conversions return std::errc(): ok, invalid_argument: not that
// type, result_out_of_range. YAML 1.2 core schema spellings (.inf, -.inf, .nan for floats);
// quoted strings are not numbers.

std::errc read_config_bool(std::string_view text, bool& out);
std::errc read_config_number(std::string_view text, int& out);
std::errc read_config_number(std::string_view text, uint32_t& out);
std::errc read_config_number(std::string_view text, int64_t& out);
std::errc read_config_number(std::string_view text, uint64_t& out);
std::errc read_config_number(std::string_view text, float& out);
std::errc read_config_number(std::string_view text, double& out);

/// Shortest text that reads back to the same value ("3.0", "1.5e-5", ".inf").
std::string number_config_text(int64_t value);
std::string number_config_text(uint64_t value);
std::string number_config_text(float value);
std::string number_config_text(double value);
std::string quoted_config_text(std::string_view text);  ///< a double-quoted YAML string

template <class T>
concept ConfigEnum = std::is_enum_v<T> && requires(T e) {
  config_enum_names(e);
};

template <class T>
std::string config_expected(const T&) {
  if constexpr (std::is_same_v<T, bool>) {
    return "true or false";
  } else if constexpr (std::is_same_v<T, std::string>) {
    return "a string";
  } else if constexpr (std::is_same_v<T, std::optional<double>>) {
    return "a number or null";
  } else if constexpr (ConfigEnum<T>) {
    std::string names;
    const auto& table = config_enum_names(T{});
    for (size_t i = 0; i < table.size(); ++i) {
      names += (i == 0 ? "" : i + 1 == table.size() ? " or " : ", ") + std::string(table[i].second);
    }
    return names;
  } else if constexpr (std::is_unsigned_v<T>) {
    return "a non-negative integer";
  } else if constexpr (std::is_integral_v<T>) {
    return "an integer";
  } else {
    return "a number";
  }
}

/// Converts one scalar node into `out` (unchanged on failure).
template <class T>
std::errc read_config_scalar(const ConfigNode& node, T& out) {
  using Kind = ConfigNode::Kind;
  if constexpr (std::is_same_v<T, std::optional<double>>) {
    if (node.kind == Kind::kNull) {
      out.reset();
      return std::errc();
    }
    double value = 0.0;
    const std::errc ec = read_config_scalar(node, value);
    if (ec == std::errc()) out = value;
    return ec;
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (node.kind != Kind::kPlain && node.kind != Kind::kQuoted) return std::errc::invalid_argument;
    out = node.text;
    return std::errc();
  } else if constexpr (ConfigEnum<T>) {
    if (node.kind != Kind::kPlain && node.kind != Kind::kQuoted) return std::errc::invalid_argument;
    for (const auto& [value, name] : config_enum_names(T{})) {
      if (node.text == name) {
        out = value;
        return std::errc();
      }
    }
    return std::errc::invalid_argument;
  } else {
    if (node.kind != Kind::kPlain) return std::errc::invalid_argument;
    if constexpr (std::is_same_v<T, bool>) {
      return read_config_bool(node.text, out);
    } else {
      return read_config_number(node.text, out);
    }
  }
}

/// Converts `node` into `out`; an error names `key` and the expected type.
template <class T>
Status read_config_field(const std::string& key, const ConfigNode& node, T& out) {
  const std::errc ec = read_config_scalar(node, out);
  if (ec == std::errc()) return std::nullopt;
  const std::string got = describe_config_node(node);
  if (ec == std::errc::result_out_of_range) {
    return Error{ErrorCode::kParseError, key + ": " + got + " is out of range"};
  }
  return Error{ErrorCode::kParseError, key + ": expected " + config_expected(out) + ", got " + got};
}

/// The field's value as YAML text.
template <class T>
std::string config_value_text(const T& value) {
  if constexpr (std::is_same_v<T, bool>) {
    return value ? "true" : "false";
  } else if constexpr (std::is_same_v<T, std::string>) {
    return quoted_config_text(value);
  } else if constexpr (std::is_same_v<T, std::optional<double>>) {
    return value ? number_config_text(*value) : "null";
  } else if constexpr (ConfigEnum<T>) {
    for (const auto& [v, name] : config_enum_names(T{})) {
      if (v == value) return std::string(name);
    }
    SPLATMAP_CHECK(false, "config_value_text: enum value without a name");
    return "";
  } else if constexpr (std::is_floating_point_v<T>) {
    return number_config_text(value);
  } else if constexpr (std::is_unsigned_v<T>) {
    return number_config_text(static_cast<uint64_t>(value));
  } else {
    return number_config_text(static_cast<int64_t>(value));
  }
}

// ---- Whole tables. `visit(config, v)` walks the table (e.g. a lambda calling
// visit_pipeline_config_fields(config, v)).

template <class Config, class Visit>
ConfigKeys config_keys(Visit&& visit, std::span<const UnlistedConfigFields> unlisted) {
  ConfigKeys keys;
  keys.unlisted.assign(unlisted.begin(), unlisted.end());
  const Config defaults{};
  visit(defaults, [&keys](std::string_view name, const auto&, const char*) {
    keys.fields.emplace(name);
    for (size_t dot = name.find('.'); dot != std::string_view::npos;
         dot = name.find('.', dot + 1)) {
      keys.sections.emplace(name.substr(0, dot));
    }
  });
  return keys;
}

/// Parses YAML text over `config`: keys present replace its values, absent ones keep them.
template <class Config, class Visit>
Status parse_config_fields(const std::string& yaml_text, const ConfigKeys& keys, Visit&& visit,
                           Config& config) {
  Result<std::map<std::string, ConfigNode>> nodes = read_config_nodes(yaml_text, keys);
  if (!nodes) return nodes.error();
  Status status;
  visit(config, [&](std::string_view name, auto& field, const char*) {
    if (status) return;
    const auto it = nodes->find(std::string(name));
    if (it != nodes->end()) status = read_config_field(it->first, it->second, field);
  });
  return status;
}

template <class Config, class Visit>
std::string format_config_fields(std::string_view header, Visit&& visit, const Config& config) {
  std::vector<ConfigLine> lines;
  visit(config, [&lines](std::string_view name, const auto& field, const char* doc) {
    lines.push_back({std::string(name), config_value_text(field), doc});
  });
  return render_config(header, lines);
}

}  // namespace splatmap
