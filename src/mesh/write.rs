//! Mesh writers for every format the readers accept: OBJ, binary and ASCII STL, OFF, PLY.
//!
//! Output is deterministic: the same mesh gives the same bytes. Text formats print `f64` with
//! Rust's `{}` (the shortest decimal that parses back to the same value), so a written-then-read
//! mesh is bit-identical; STL stores `f32` by specification, so it round-trips only meshes whose
//! coordinates are `f32`-representable. Writers write many small pieces: pass a
//! [`std::io::BufWriter`] when writing to a file.
//!
//! References: as for the readers ([`super`] module doc).

use std::io::{self, Write};

use nalgebra::Point3;

/// Binary encodings of PLY.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyEncoding {
    /// `format ascii 1.0`.
    Ascii,
    /// `format binary_little_endian 1.0`.
    BinaryLittleEndian,
    /// `format binary_big_endian 1.0`.
    BinaryBigEndian,
}

fn comment_lines(w: &mut impl Write, prefix: &str, text: &str) -> io::Result<()> {
    for line in text.lines() {
        writeln!(w, "{prefix}{line}")?;
    }
    Ok(())
}

/// Writes a mesh as Wavefront OBJ (`v` and 1-based `f` lines), after `header_comment` as `#` lines.
pub fn write_obj(
    mesh_vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
    header_comment: &str,
    w: &mut impl Write,
) -> io::Result<()> {
    comment_lines(w, "# ", header_comment)?;
    for p in mesh_vertices {
        writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for t in triangles {
        writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    Ok(())
}

/// Unit normal of a triangle (zero for a degenerate one), for STL's facet records.
fn normal(v: &[Point3<f64>], t: &[u32; 3]) -> [f64; 3] {
    let [a, b, c] = t.map(|i| v[i as usize]);
    let n = (b - a).cross(&(c - a));
    let len = n.norm();
    if len > 0.0 {
        (n / len).into()
    } else {
        [0.0; 3]
    }
}

/// Writes a binary STL: `header` (truncated or space-padded to 80 bytes), count, records with
/// computed normals and zero attributes. Coordinates are rounded to `f32`.
pub fn write_stl_binary(
    mesh_vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
    header: &str,
    w: &mut impl Write,
) -> io::Result<()> {
    let mut h = [b' '; 80];
    let bytes = header.as_bytes();
    h[..bytes.len().min(80)].copy_from_slice(&bytes[..bytes.len().min(80)]);
    w.write_all(&h)?;
    let n = u32::try_from(triangles.len())
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "more than 2^32 triangles"))?;
    w.write_all(&n.to_le_bytes())?;
    let mut rec = [0u8; 50];
    for t in triangles {
        let mut values = [0.0f32; 12];
        for (k, c) in normal(mesh_vertices, t).iter().enumerate() {
            values[k] = *c as f32;
        }
        for (j, &i) in t.iter().enumerate() {
            let p = mesh_vertices[i as usize];
            for k in 0..3 {
                values[3 + 3 * j + k] = p[k] as f32;
            }
        }
        for (k, v) in values.iter().enumerate() {
            rec[4 * k..4 * k + 4].copy_from_slice(&v.to_le_bytes());
        }
        w.write_all(&rec)?;
    }
    Ok(())
}

/// Writes an ASCII STL named `name` (the word after `solid`).
pub fn write_stl_ascii(
    mesh_vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
    name: &str,
    w: &mut impl Write,
) -> io::Result<()> {
    writeln!(w, "solid {name}")?;
    for t in triangles {
        let n = normal(mesh_vertices, t);
        writeln!(
            w,
            "  facet normal {} {} {}\n    outer loop",
            n[0], n[1], n[2]
        )?;
        for &i in t {
            let p = mesh_vertices[i as usize];
            writeln!(w, "      vertex {} {} {}", p.x, p.y, p.z)?;
        }
        writeln!(w, "    endloop\n  endfacet")?;
    }
    writeln!(w, "endsolid {name}")
}

/// Writes an OFF file (`OFF`, `#` comment lines, counts, vertices, `3 a b c` faces).
pub fn write_off(
    mesh_vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
    header_comment: &str,
    w: &mut impl Write,
) -> io::Result<()> {
    writeln!(w, "OFF")?;
    comment_lines(w, "# ", header_comment)?;
    writeln!(w, "{} {} 0", mesh_vertices.len(), triangles.len())?;
    for p in mesh_vertices {
        writeln!(w, "{} {} {}", p.x, p.y, p.z)?;
    }
    for t in triangles {
        writeln!(w, "3 {} {} {}", t[0], t[1], t[2])?;
    }
    Ok(())
}

/// Writes a PLY file: `double` x, y, z and `list uchar int vertex_indices`, in `encoding`.
pub fn write_ply(
    mesh_vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
    header_comment: &str,
    encoding: PlyEncoding,
    w: &mut impl Write,
) -> io::Result<()> {
    let format = match encoding {
        PlyEncoding::Ascii => "ascii",
        PlyEncoding::BinaryLittleEndian => "binary_little_endian",
        PlyEncoding::BinaryBigEndian => "binary_big_endian",
    };
    writeln!(w, "ply\nformat {format} 1.0")?;
    comment_lines(w, "comment ", header_comment)?;
    writeln!(
        w,
        "element vertex {}\nproperty double x\nproperty double y\nproperty double z\n\
         element face {}\nproperty list uchar int vertex_indices\nend_header",
        mesh_vertices.len(),
        triangles.len()
    )?;
    let index = |i: u32| {
        i32::try_from(i).map_err(|_| {
            io::Error::new(io::ErrorKind::InvalidInput, "vertex index exceeds PLY int")
        })
    };
    match encoding {
        PlyEncoding::Ascii => {
            for p in mesh_vertices {
                writeln!(w, "{} {} {}", p.x, p.y, p.z)?;
            }
            for t in triangles {
                writeln!(w, "3 {} {} {}", t[0], t[1], t[2])?;
            }
        }
        PlyEncoding::BinaryLittleEndian | PlyEncoding::BinaryBigEndian => {
            let big = encoding == PlyEncoding::BinaryBigEndian;
            for p in mesh_vertices {
                for c in [p.x, p.y, p.z] {
                    w.write_all(&if big {
                        c.to_be_bytes()
                    } else {
                        c.to_le_bytes()
                    })?;
                }
            }
            for t in triangles {
                w.write_all(&[3])?;
                for &i in t {
                    let i = index(i)?;
                    w.write_all(&if big {
                        i.to_be_bytes()
                    } else {
                        i.to_le_bytes()
                    })?;
                }
            }
        }
    }
    Ok(())
}

/// Writes a mesh to `path` in the format its extension names (`.obj`, `.stl` binary, `.off`,
/// `.ply` binary little-endian), with `header` as its comment or STL header. The file is written
/// beside its destination and renamed into place, so a reader never sees half a mesh and a
/// failed write leaves no file behind.
pub fn write_mesh_file(
    path: &std::path::Path,
    mesh_vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
    header: &str,
) -> io::Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if !matches!(ext.as_str(), "obj" | "stl" | "off" | "ply") {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "{}: unknown mesh format {ext:?} (use .stl, .obj, .off or .ply)",
                path.display()
            ),
        ));
    }
    crate::output::write_atomically(path, |w| match ext.as_str() {
        "obj" => write_obj(mesh_vertices, triangles, header, w),
        "stl" => write_stl_binary(mesh_vertices, triangles, header, w),
        "off" => write_off(mesh_vertices, triangles, header, w),
        _ => write_ply(
            mesh_vertices,
            triangles,
            header,
            PlyEncoding::BinaryLittleEndian,
            w,
        ),
    })
}
