#include "core/trajectory/trajectory.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdlib>

namespace splatmap {
namespace {

// Splits on whitespace and commas; returns false if a token is not a finite number.
bool parse_numbers(std::string_view line, std::vector<double>& out) {
  out.clear();
  std::string token;
  auto flush = [&]() {
    if (token.empty()) return true;
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    const bool ok = end == token.c_str() + token.size() && std::isfinite(v);
    out.push_back(v);
    token.clear();
    return ok;
  };
  for (char c : line) {
    if (c == ' ' || c == '\t' || c == ',' || c == '\r') {
      if (!flush()) return false;
    } else {
      token.push_back(c);
    }
  }
  return flush();
}

}  // namespace

Result<Trajectory> parse_tum_trajectory(std::string_view text) {
  Trajectory traj;
  std::vector<double> v;
  size_t line_no = 0;
  size_t pos = 0;
  while (pos <= text.size()) {
    const size_t eol = std::min(text.find('\n', pos), text.size());
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string_view::npos || line[first] == '#') continue;
    if (!parse_numbers(line, v) || v.size() != 8) {
      return Error{ErrorCode::kParseError, "line " + std::to_string(line_no) +
                                               ": expected 8 numbers 't tx ty tz qx qy qz qw'"};
    }
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (!(q.norm() > 1e-6)) {
      return Error{ErrorCode::kParseError, "line " + std::to_string(line_no) + ": zero quaternion"};
    }
    traj.push_back({v[0], SE3(q, Eigen::Vector3d(v[1], v[2], v[3]))});
  }
  return traj;
}

std::string format_tum_trajectory(const Trajectory& trajectory) {
  std::string out = "# timestamp tx ty tz qx qy qz qw\n";
  std::array<char, 64> buf{};
  // Appends `v` with `precision` (fixed: digits after the point; general: significant digits).
  auto append = [&](double v, std::chars_format fmt, int precision, char sep) {
    const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v, fmt, precision);
    out.append(buf.data(), res.ptr);
    out.push_back(sep);
  };
  constexpr int kTimeDecimals = 6;      // microseconds, as in TUM files
  constexpr int kValueSignificant = 9;  // float-exact, sub-nanometre at room scale
  for (const auto& p : trajectory) {
    const auto& t = p.T_w_c.translation();
    const auto& q = p.T_w_c.rotation();
    append(p.t_s, std::chars_format::fixed, kTimeDecimals, ' ');
    for (double v : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z()}) {
      append(v, std::chars_format::general, kValueSignificant, ' ');
    }
    append(q.w(), std::chars_format::general, kValueSignificant, '\n');
  }
  return out;
}

Result<SE3> interpolate_pose(const Trajectory& sorted, double t_s, double max_gap_s,
                             double max_extrapolation_s) {
  if (sorted.empty()) return Error{ErrorCode::kInvalidArgument, "empty trajectory"};
  auto it = std::lower_bound(sorted.begin(), sorted.end(), t_s,
                             [](const StampedPose& p, double t) { return p.t_s < t; });
  if (it == sorted.begin() || it == sorted.end()) {
    const StampedPose& edge = it == sorted.begin() ? sorted.front() : sorted.back();
    if (std::abs(edge.t_s - t_s) <= max_extrapolation_s) return edge.T_w_c;
    return Error{ErrorCode::kInvalidArgument, "time outside the trajectory"};
  }
  const StampedPose& b = *it;
  const StampedPose& a = *(it - 1);
  if (b.t_s - a.t_s > max_gap_s) {
    return Error{ErrorCode::kInvalidArgument, "gap in trajectory around the requested time"};
  }
  const double s = b.t_s > a.t_s ? (t_s - a.t_s) / (b.t_s - a.t_s) : 0.0;
  return interpolate(a.T_w_c, b.T_w_c, s);
}

}  // namespace splatmap
