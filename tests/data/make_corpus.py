#!/usr/bin/env python3
"""Writes the broken-file corpus used by tests/mesh_io.rs. Deterministic: run it from any
directory, it rewrites the files beside itself byte for byte.

Every file is a small closed solid (a unit cube, a right tetrahedron) or a single defect made on
one, so the expected numbers in the tests can be derived by hand (see the comments there).
"""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))

# Unit cube: vertex i has coordinates (bit 0, bit 1, bit 2) of i. Triangles counter-clockwise
# seen from outside (0-based).
CUBE_V = [(i & 1, (i >> 1) & 1, (i >> 2) & 1) for i in range(8)]
CUBE_T = [
    (0, 2, 1), (1, 2, 3),  # z = 0
    (4, 5, 6), (5, 7, 6),  # z = 1
    (0, 1, 4), (1, 5, 4),  # y = 0
    (2, 6, 3), (3, 6, 7),  # y = 1
    (0, 4, 2), (2, 4, 6),  # x = 0
    (1, 3, 5), (3, 7, 5),  # x = 1
]
# Right tetrahedron with legs 1 along the axes.
TET_V = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
TET_T = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def write(name, data):
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(os.path.join(HERE, name), mode, newline="" if mode == "w" else None) as f:
        f.write(data)


def obj(vertices, triangles, comment):
    out = [f"# {comment}\n"]
    out += [f"v {x} {y} {z}\n" for (x, y, z) in vertices]
    out += [f"f {a + 1} {b + 1} {c + 1}\n" for (a, b, c) in triangles]
    return "".join(out)


def stl_record(vertices, t):
    rec = struct.pack("<3f", 0.0, 0.0, 0.0)
    for i in t:
        rec += struct.pack("<3f", *map(float, vertices[i]))
    return rec + b"\0\0"


def stl_binary(vertices, triangles, header, declared=None):
    n = len(triangles) if declared is None else declared
    head = header.encode().ljust(80, b" ")[:80]
    return head + struct.pack("<I", n) + b"".join(stl_record(vertices, t) for t in triangles)


def flip(triangles):
    return [(a, c, b) for (a, b, c) in triangles]


# Open mesh: the cube without its last triangle: that triangle's 3 edges become boundary edges.
write("open_mesh.obj", obj(CUBE_V, CUBE_T[:-1], "unit cube, last triangle missing"))

# Non-manifold: two tetrahedra sharing the edge between vertices 0 and 1 (each tetrahedron
# puts 2 triangles on it: 4 in all); every other edge is shared by exactly two triangles.
second = [(0, 0, 0), (1, 0, 0), (0, -1, 0), (0, 0, -1)]
v = TET_V + second[2:]
# Map the second tetrahedron's local vertices 0,1,2,3 to 0,1,4,5 and mirror it through y and z
# (a rotation by pi about the x axis), which keeps its triangles outward.
m = {0: 0, 1: 1, 2: 4, 3: 5}
t = TET_T + [tuple(m[i] for i in tri) for tri in TET_T]
write("non_manifold.obj", obj(v, t, "two tetrahedra sharing an edge"))

# Inconsistent orientation: the cube with triangle 3 flipped (its 3 edges are then traversed
# in the same direction by both neighbours).
t = list(CUBE_T)
t[3] = flip([t[3]])[0]
write("flipped_face.obj", obj(CUBE_V, t, "unit cube, triangle 3 flipped"))

# Inverted: every triangle of the cube flipped; accepted, flipped back with a warning.
lines = ["OFF\n", "# unit cube, inside out\n", "8 12 0\n"]
lines += [f"{x} {y} {z}\n" for (x, y, z) in CUBE_V]
lines += [f"3 {a} {b} {c}\n" for (a, b, c) in flip(CUBE_T)]
write("inverted.off", "".join(lines))

# NaN coordinate at vertex 5 (0-based).
v = list(CUBE_V)
v[5] = ("nan", 0, 1)
write("nan.obj", obj(v, CUBE_T, "unit cube, vertex 5 has a NaN x"))

# Empty file.
write("empty.obj", "")

# Truncated binary STL: header announces 1200 triangles (84 + 50 * 1200 = 60084 bytes), the file
# is cut at 4000 bytes.
full = stl_binary(CUBE_V, CUBE_T * 100, "binary STL cut short", declared=1200)
write("truncated.stl", full[:4000])

# Truncated ASCII PLY: the cube, cut after the 5th face line.
head = "ply\nformat ascii 1.0\ncomment unit cube, cut short\nelement vertex 8\nproperty float x\n" \
       "property float y\nproperty float z\nelement face 12\nproperty list uchar int vertex_indices\nend_header\n"
body = [f"{x} {y} {z}\n" for (x, y, z) in CUBE_V] + [f"3 {a} {b} {c}\n" for (a, b, c) in CUBE_T[:5]]
write("truncated_ascii.ply", head + "".join(body))


def ply_binary(endian, scale):
    """The cube scaled by `scale`: float x y z plus a uchar colour, int indices, an extra
    element; big (">") or little ("<") endian."""
    enc = {"<": "binary_little_endian", ">": "binary_big_endian"}[endian]
    h = (f"ply\nformat {enc} 1.0\ncomment unit cube scaled by {scale}\nelement vertex 8\n"
         "property float32 x\nproperty float32 y\nproperty float32 z\nproperty uchar red\n"
         "element face 12\nproperty list uchar int32 vertex_indices\nproperty ushort tag\n"
         "element material 1\nproperty list uchar float coefficients\nend_header\n").encode()
    b = b"".join(struct.pack(endian + "3fB", x * scale, y * scale, z * scale, 200) for (x, y, z) in CUBE_V)
    b += b"".join(struct.pack(endian + "B3iH", 3, *tri, 7) for tri in CUBE_T)
    b += struct.pack(endian + "B2f", 2, 0.5, 0.25)
    return h + b


write("cube_big_endian.ply", ply_binary(">", 2))
write("cube_little_endian.ply", ply_binary("<", 3))

# Coplanar: a unit square, both sides (a closed but flat double sheet).
sq = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
write("flat.obj", obj(sq, [(0, 1, 2), (0, 2, 3), (0, 2, 1), (0, 3, 2)], "flat square, both sides"))

# Too few points: one triangle, both sides.
write("too_few_points.obj", obj(TET_V[:3], [(0, 1, 2), (0, 2, 1)], "one triangle, both sides"))

# Face index out of range: 9 vertices (the cube and one unused), face on line 17 refers to 12.
lines = ["# cube with a bad face index\n", "o cube\n"]
lines += [f"v {x} {y} {z}\n" for (x, y, z) in CUBE_V + [(5, 5, 5)]]
lines += ["g faces\n", "s off\n", "usemtl none\n"]
lines += [f"f {a + 1} {b + 1} {c + 1}\n" for (a, b, c) in CUBE_T]
assert lines[16].startswith("f ")
lines[16] = "f 1 2 12\n"  # line 17
write("bad_index.obj", "".join(lines))

# Two shells: the unit cube and a cube of side 2 at x in [3, 5]; volume 1 + 8 = 9.
v = CUBE_V + [(3 + 2 * x, 2 * y, 2 * z) for (x, y, z) in CUBE_V]
t = CUBE_T + [(a + 8, b + 8, c + 8) for (a, b, c) in CUBE_T]
write("two_shells.obj", obj(v, t, "two disjoint cubes"))

# Unknown extension.
write("cube.xyz", obj(CUBE_V, CUBE_T, "an OBJ under an unknown extension"))

# A .stl file with ASCII content: the tetrahedron, with a polygon-free CRLF layout.
out = ["solid tet\r\n"]
for tri in TET_T:
    out.append("  facet normal 0 0 0\r\n    outer loop\r\n")
    out += [f"      vertex {float(x)} {float(y)} {float(z)}\r\n" for (x, y, z) in (TET_V[i] for i in tri)]
    out.append("    endloop\r\n  endfacet\r\n")
out.append("endsolid tet\r\n")
write("ascii.stl", "".join(out))

# Binary STL whose header starts with "solid" (as many exporters write).
write("solid_header.stl", stl_binary(CUBE_V, CUBE_T, "solid cube written by a binary exporter"))
