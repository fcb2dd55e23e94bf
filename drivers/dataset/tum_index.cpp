#include "drivers/dataset/tum_index.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace splatmap {
namespace {

bool parse_time(const std::string& token, double& t_s) {
  char* end = nullptr;
  t_s = std::strtod(token.c_str(), &end);
  return !token.empty() && end == token.c_str() + token.size() && std::isfinite(t_s);
}

// Calls fn(tokens, line_no) for every non-comment, non-blank line; stops at the first error.
template <class Fn>
Status for_each_line(std::string_view text, Fn fn) {
  std::istringstream in{std::string(text)};
  std::string line;
  std::vector<std::string> tokens;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    std::istringstream words(line);
    tokens.clear();
    for (std::string w; words >> w;) tokens.push_back(w);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    if (Status s = fn(tokens, line_no)) return s;
  }
  return std::nullopt;
}

Error bad_line(int line_no, const char* expected) {
  return Error{ErrorCode::kParseError,
               "line " + std::to_string(line_no) + ": expected '" + expected + "'"};
}

}  // namespace

Result<std::vector<StampedPath>> parse_tum_list(std::string_view text) {
  std::vector<StampedPath> list;
  Status s = for_each_line(text, [&](const std::vector<std::string>& tok, int line_no) -> Status {
    StampedPath p;
    if (tok.size() < 2 || !parse_time(tok[0], p.t_s)) return bad_line(line_no, "timestamp path");
    p.path = tok[1];
    list.push_back(std::move(p));
    return std::nullopt;
  });
  if (s) return *s;
  return list;
}

Result<std::vector<TumEntry>> parse_tum_associations(std::string_view text) {
  std::vector<TumEntry> entries;
  Status s = for_each_line(text, [&](const std::vector<std::string>& tok, int line_no) -> Status {
    TumEntry e;
    e.depth.emplace();
    if (tok.size() < 4 || !parse_time(tok[0], e.rgb.t_s) || !parse_time(tok[2], e.depth->t_s)) {
      return bad_line(line_no, "t_rgb rgb_path t_depth depth_path");
    }
    e.rgb.path = tok[1];
    e.depth->path = tok[3];
    entries.push_back(std::move(e));
    return std::nullopt;
  });
  if (s) return *s;
  return entries;
}

std::vector<TumEntry> associate_tum(const std::vector<StampedPath>& rgb,
                                    std::vector<StampedPath> depth, double max_dt_s) {
  const auto by_time = [](const StampedPath& a, const StampedPath& b) { return a.t_s < b.t_s; };
  std::stable_sort(depth.begin(), depth.end(), by_time);
  std::vector<TumEntry> entries;
  entries.reserve(rgb.size());
  for (const StampedPath& c : rgb) {
    TumEntry e{c, std::nullopt};
    const auto it = std::lower_bound(depth.begin(), depth.end(), c, by_time);
    const StampedPath* best = nullptr;
    if (it != depth.end()) best = &*it;
    if (it != depth.begin() && (!best || c.t_s - (it - 1)->t_s < best->t_s - c.t_s)) {
      best = &*(it - 1);
    }
    if (best && std::abs(best->t_s - c.t_s) <= max_dt_s) e.depth = *best;
    entries.push_back(std::move(e));
  }
  return entries;
}

}  // namespace splatmap
