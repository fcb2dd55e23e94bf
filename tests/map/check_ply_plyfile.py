#!/usr/bin/env python3
"""Interop check of splatmap's 3DGS PLY files with the independent PyPI package plyfile.

  check_ply_plyfile.py check FILE DEGREE N   read FILE with plyfile; compare header, names, types
                                             and values with the fixture formula
  check_ply_plyfile.py write FILE            write a degree-1, 5-vertex file with plyfile in a
                                             shuffled order, with extra properties and a face
                                             element, for the C++ reader

Values follow formula_map() in tests/map/map_fixtures.hpp (exact binary fractions, so == is
fair). Exit 0 on success, 1 on a mismatch, 2 when plyfile or numpy is missing.
"""
import sys

try:
    import numpy as np
    from plyfile import PlyData, PlyElement
except ImportError as err:
    print(f"check_ply_plyfile.py: {err} (pip install plyfile numpy)", file=sys.stderr)
    sys.exit(2)

QUATS = [(1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1),
         (0.5, 0.5, 0.5, 0.5), (0.5, -0.5, 0.5, -0.5)]
WRITE_DEGREE = 1
WRITE_COUNT = 5


def rest_count(degree):
    return 3 * ((degree + 1) ** 2 - 1)


def property_names(degree):
    return (["x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"]
            + [f"f_rest_{k}" for k in range(rest_count(degree))]
            + ["opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"])


def expected(degree, n):
    """Property name -> float32 array [n] from the fixture formula."""
    i = np.arange(n)
    cols = {}
    for c, axis in enumerate("xyz"):
        cols[axis] = ((3 * i + c) % 11) * 0.5 - 2.5
        cols[f"n{axis}"] = np.zeros(n)
        cols[f"f_dc_{c}"] = ((i + 2 * c) % 7) * 0.125 - 0.375
        cols[f"scale_{c}"] = -((i + c) % 5) * 0.25 - 1.0
    for j in range(rest_count(degree)):
        cols[f"f_rest_{j}"] = ((5 * i + j) % 13) * 0.0625 - 0.375
    cols["opacity"] = (i % 9) * 0.5 - 2.0
    for k in range(4):
        cols[f"rot_{k}"] = np.array([QUATS[v % len(QUATS)][k] for v in i], dtype=np.float64)
    return {name: col.astype(np.float32) for name, col in cols.items()}


def check(path, degree, n):
    problems = []
    with open(path, "rb") as f:
        head = f.read(10 * 1024)  # antimatter15/splat reads the header from the first 10 KB
    if b"end_header\n" not in head or b"\r" in head.split(b"end_header")[0]:
        problems.append("header is not LF-only within the first 10 KB")
    ply = PlyData.read(path)
    if ply.text or ply.byte_order != "<":
        problems.append(f"format: text={ply.text} byte_order={ply.byte_order}")
    if [e.name for e in ply.elements] != ["vertex"]:
        problems.append(f"elements: {[e.name for e in ply.elements]}")
    vertex = ply["vertex"]
    names = [p.name for p in vertex.properties]
    if names != property_names(degree):
        problems.append(f"property order: {names}")
    if vertex.count != n:
        problems.append(f"count {vertex.count} != {n}")
    for prop in vertex.properties:
        if prop.val_dtype != "f4":
            problems.append(f"{prop.name} has dtype {prop.val_dtype}")
    if not problems:
        for name, want in expected(degree, n).items():
            got = vertex[name]
            if got.dtype != np.float32 or not np.array_equal(got, want):
                problems.append(f"{name}: got {got[:6]} want {want[:6]}")
    for p in problems:
        print(f"{path}: {p}", file=sys.stderr)
    return 1 if problems else 0


def write(path):
    cols = expected(WRITE_DEGREE, WRITE_COUNT)
    names = [n for n in property_names(WRITE_DEGREE) if n not in ("nx", "ny", "nz")][::-1]
    names.insert(4, "red")
    names.insert(9, "confidence")
    dtype = [(n, "u1" if n == "red" else "f8" if n == "confidence" else "f4") for n in names]
    rows = np.zeros(WRITE_COUNT, dtype=dtype)
    for n in names:
        rows[n] = cols[n] if n in cols else 7
    faces = np.zeros(1, dtype=[("vertex_indices", "i4", (3,))])
    faces["vertex_indices"][0] = (0, 1, 2)
    PlyData([PlyElement.describe(rows, "vertex"), PlyElement.describe(faces, "face")],
            text=False, byte_order="<", comments=["written by plyfile"]).write(path)
    return 0


def main(argv):
    if len(argv) == 5 and argv[1] == "check":
        return check(argv[2], int(argv[3]), int(argv[4]))
    if len(argv) == 3 and argv[1] == "write":
        return write(argv[2])
    print(__doc__, file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
