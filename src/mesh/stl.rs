//! STL reader, binary and ASCII.
//!
//! Reference: 3D Systems, *StereoLithography Interface Specification* (1988/1989); the binary
//! layout is an 80-byte header, a little-endian `u32` triangle count `n`, then `n` records of 50
//! bytes (normal and three vertices as 12 `f32`, a `u16` attribute). ASCII is
//! `solid name / facet normal … / outer loop / vertex x y z ×3 / endloop / endfacet / endsolid`.
//!
//! Binary or ASCII is decided by content, not by the header's first word, because many binary
//! exporters write `solid …` into the header. A file is ASCII if it starts with `solid`, contains
//! no NUL byte, and parses as ASCII; otherwise it is binary, and a binary file whose size is not
//! `84 + 50·n` is truncated (smaller) or carries trailing bytes (larger, accepted with a warning).
//! Facet normals are ignored: orientation comes from the vertex order.
//!
//! Hand-written rather than `stl_io`: that crate reports neither line numbers nor the expected and
//! actual sizes of a truncated file, and reads coordinates as `f32` only.

use nalgebra::Point3;

use super::error::{Location, MeshError};
use super::{fan, lines, Ctx, Raw};

/// Size of the binary header plus the triangle count.
const HEADER: usize = 84;
/// Size of one binary triangle record.
const RECORD: usize = 50;

pub(crate) fn read(ctx: &Ctx, data: &[u8]) -> Result<Raw, MeshError> {
    let trimmed = data
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(data.len());
    let looks_ascii = data[trimmed..].starts_with(b"solid") && !data.contains(&0);
    if looks_ascii {
        match read_ascii(ctx, data) {
            Ok(raw) => return Ok(raw),
            // A binary file whose header and data happen to contain no NUL byte.
            Err(_) if binary_size_matches(data) => {}
            Err(e) => return Err(e),
        }
    }
    read_binary(ctx, data)
}

/// Whether the first kilobyte is printable ASCII text (binary STL headers are often text too,
/// but then their triangle records are not).
fn looks_like_text(data: &[u8]) -> bool {
    data.iter()
        .take(1024)
        .all(|&b| b.is_ascii_graphic() || b.is_ascii_whitespace())
}

fn binary_size_matches(data: &[u8]) -> bool {
    data.len() >= HEADER
        && HEADER as u64 + RECORD as u64 * u64::from(count(data)) == data.len() as u64
}

fn count(data: &[u8]) -> u32 {
    u32::from_le_bytes([data[80], data[81], data[82], data[83]])
}

fn read_binary(ctx: &Ctx, data: &[u8]) -> Result<Raw, MeshError> {
    if data.len() < HEADER {
        return Err(ctx.truncated(
            "binary STL",
            format!(
                "file has {} bytes, less than the 84-byte header",
                data.len()
            ),
        ));
    }
    let n = count(data);
    let expected = HEADER as u64 + RECORD as u64 * u64::from(n);
    // Text that is not an ASCII STL read as binary gives a nonsense count: say what it is.
    if (data.len() as u64) != expected && looks_like_text(data) {
        return Err(ctx.parse(
            Location::Byte(0),
            "this is text but not an ASCII STL (which starts with `solid`), and its size does not \
             fit a binary STL: is it another format (OBJ, OFF, PLY) named .stl?",
        ));
    }
    if (data.len() as u64) >= expected {
        ctx.check_size(u64::from(n))?;
    }
    if (data.len() as u64) < expected {
        return Err(ctx.truncated(
            "binary STL",
            format!(
                "header says {n} triangles ({expected} bytes), file has {} bytes",
                data.len()
            ),
        ));
    }
    let mut warnings = Vec::new();
    if data.len() as u64 > expected {
        warnings.push(format!(
            "binary STL: {} bytes after the {n} triangles the header announces, ignored",
            data.len() as u64 - expected
        ));
    }
    let n = n as usize;
    let mut vertices = Vec::with_capacity(3 * n);
    let f =
        |b: &[u8], i: usize| f64::from(f32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]));
    for rec in data[HEADER..HEADER + RECORD * n].chunks_exact(RECORD) {
        for v in 0..3 {
            let o = 12 + 12 * v;
            vertices.push(Point3::new(f(rec, o), f(rec, o + 4), f(rec, o + 8)));
        }
    }
    let triangles = (0..n as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    Ok(Raw {
        vertices,
        triangles,
        warnings,
    })
}

fn read_ascii(ctx: &Ctx, data: &[u8]) -> Result<Raw, MeshError> {
    let mut vertices: Vec<Point3<f64>> = Vec::with_capacity(data.len() / 100);
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(data.len() / 250);
    // Vertex number where the current `outer loop` started, if inside one.
    let mut loop_start: Option<usize> = None;
    let mut in_solid = false;
    let mut polygon: Vec<u32> = Vec::new();
    for (line_no, line) in lines(ctx, data) {
        let line = line?;
        let at = Location::Line(line_no);
        let mut tok = line.split_ascii_whitespace();
        let Some(word) = tok.next() else { continue };
        match word {
            "solid" => {
                if in_solid {
                    return Err(ctx.parse(at, "`solid` inside a solid"));
                }
                in_solid = true;
            }
            "endsolid" => in_solid = false,
            "facet" | "endfacet" if in_solid => {}
            "outer" if in_solid => loop_start = Some(vertices.len()),
            "vertex" if loop_start.is_some() => {
                let mut c = [0.0; 3];
                for x in &mut c {
                    let t = tok
                        .next()
                        .ok_or_else(|| ctx.parse(at, "vertex needs 3 coordinates"))?;
                    *x = t
                        .parse()
                        .map_err(|_| ctx.parse(at, format!("bad coordinate {t:?}")))?;
                }
                vertices.push(Point3::from(c));
            }
            "endloop" => {
                let start = loop_start
                    .take()
                    .ok_or_else(|| ctx.parse(at, "`endloop` without `outer loop`"))?;
                let k = vertices.len() - start;
                if k < 3 {
                    return Err(ctx.parse(at, format!("facet has {k} vertices, needs at least 3")));
                }
                polygon.clear();
                polygon.extend(start as u32..vertices.len() as u32);
                fan(&polygon, &mut triangles);
                ctx.check_size(triangles.len() as u64)?;
            }
            _ => return Err(ctx.parse(at, format!("unexpected {word:?} in ASCII STL"))),
        }
    }
    let mut warnings = Vec::new();
    if loop_start.is_some() {
        let last = data.split(|&b| b == b'\n').count();
        return Err(ctx.truncated(
            "ASCII STL",
            format!("file ends at line {last} inside a facet"),
        ));
    }
    if in_solid {
        warnings.push("ASCII STL: no `endsolid` at the end".to_string());
    }
    Ok(Raw {
        vertices,
        triangles,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn ctx() -> Ctx<'static> {
        Ctx {
            path: Path::new("t.stl"),
            max_triangles: 1000,
        }
    }

    const TET: &str = "solid t\n facet normal 0 0 -1\n  outer loop\n   vertex 0 0 0\n   vertex 0 1 0\n   vertex 1 0 0\n  endloop\n endfacet\n\
        facet normal 0 0 0\n outer loop\n vertex 0 0 0\n vertex 0 0 1\n vertex 0 1 0\n endloop\n endfacet\nendsolid t\n";

    fn binary(header: &[u8], tris: &[[[f32; 3]; 3]], declared: u32) -> Vec<u8> {
        let mut b = header.to_vec();
        b.resize(80, b' ');
        b.extend(declared.to_le_bytes());
        for t in tris {
            b.extend([0u8; 12]);
            for v in t {
                for c in v {
                    b.extend(c.to_le_bytes());
                }
            }
            b.extend([0u8; 2]);
        }
        b
    }

    #[test]
    fn ascii_is_parsed() {
        let r = read(&ctx(), TET.as_bytes()).unwrap();
        assert_eq!(r.triangles, vec![[0, 1, 2], [3, 4, 5]]);
        assert_eq!(r.vertices[4], Point3::new(0.0, 0.0, 1.0));
    }

    #[test]
    fn ascii_errors_have_lines() {
        let bad = TET.replace("vertex 0 1 0\n   vertex 1", "vertex 0 x 0\n   vertex 1");
        let e = read(&ctx(), bad.as_bytes()).unwrap_err();
        assert_eq!(e.to_string(), "t.stl: line 5: bad coordinate \"x\"");
        let cut = &TET[..TET.find("endloop").unwrap()];
        assert_eq!(
            read(&ctx(), cut.as_bytes()).unwrap_err().kind(),
            "truncated"
        );
    }

    #[test]
    fn binary_with_solid_header() {
        let t = [[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.5, 0.0]]];
        let r = read(&ctx(), &binary(b"solid fake", &t, 1)).unwrap();
        assert_eq!(r.vertices[2], Point3::new(0.0, 1.5, 0.0));
        assert_eq!(r.triangles.len(), 1);
    }

    #[test]
    fn binary_truncated_and_too_large() {
        let t = [[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.5, 0.0]]];
        let e = read(&ctx(), &binary(b"x", &t, 3)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.stl: truncated binary STL: header says 3 triangles (234 bytes), file has 134 bytes"
        );
        // A corrupt count beyond the file's size is a truncation, found before any allocation.
        let e = read(&ctx(), &binary(b"x", &t, 4_000_000)).unwrap_err();
        assert_eq!(e.kind(), "truncated");
        // More triangles than the limit, all there: too large.
        let many = vec![t[0]; 1001];
        let e = read(&ctx(), &binary(b"x", &many, 1001)).unwrap_err();
        assert_eq!(e.kind(), "too_large");
        // Another format's text named .stl.
        let obj = b"# an OBJ file named .stl, longer than the 84 bytes of a binary STL header\n\
            v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n";
        let e = read(&ctx(), obj).unwrap_err();
        assert_eq!(e.kind(), "parse");
        assert!(e.to_string().contains("another format"), "{e}");
        assert_eq!(read(&ctx(), b"abc").unwrap_err().kind(), "truncated");
    }
}
