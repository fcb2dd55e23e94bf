#pragma once
// The 3D Gaussian Splatting PLY format (the one SuperSplat, antimatter15/splat, gsplat and
// nerfstudio read and write), as bytes in and out; files are service/io/map_file.hpp's job.
//
// Binary little-endian PLY 1.0, LF line endings, one `element vertex N` with float properties
//   x y z nx ny nz f_dc_0 f_dc_1 f_dc_2 f_rest_0 .. f_rest_{3((d+1)^2-1)-1}
//   opacity scale_0 scale_1 scale_2 rot_0 rot_1 rot_2 rot_3
// (nx..nz written as zeros, f_rest channel-major, opacity a logit, scales natural logs,
// rot = (w, x, y, z)).

#include <string>
#include <string_view>

#include "core/common/status.hpp"
#include "core/map/gaussian_map.hpp"

namespace splatmap {

/// The map as a 3DGS PLY file; little-endian on any host. Statistics are not stored.
std::string encode_ply(const GaussianMap& map);

/// Parses a 3DGS PLY. Accepts CRLF headers, comment/obj_info lines, properties in any order,
/// extra scalar properties (skipped by size), missing normals and further elements after the
/// vertices. The SH degree follows from the f_rest count (0, 9, 24, 45). Quaternions are
/// normalised. Errors (kParseError) for ascii or big-endian files, missing or non-float
/// properties, truncated data, and non-finite values (naming the vertex and property).
Result<GaussianMap> decode_ply(std::string_view bytes);

}  // namespace splatmap
