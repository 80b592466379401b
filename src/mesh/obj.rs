//! Wavefront OBJ reader (geometry only).
//!
//! Reference: Wavefront Technologies, *Advanced Visualizer* manual, Appendix B1 "Object Files
//! (.obj)". Read: `v x y z [w | r g b]` (extra values ignored) and `f` / `fo` with corners `v`,
//! `v/vt`, `v//vn` or `v/vt/vn`; indices are 1-based, negative ones count back from the last vertex
//! defined so far. Polygons are fan-triangulated. Ignored: `vt`, `vn`, `vp`, `o`, `g`, `s`,
//! `usemtl`, `mtllib`, `l`, `p` and `#` comments; other statements (free-form geometry and the
//! like) are ignored with one warning. Line continuations (`\`) are not supported.
//!
//! Hand-written rather than `tobj`: `tobj` reports parse failures without a line number and
//! without the offending index, which is what a user needs to repair a file.

use nalgebra::Point3;

use super::error::{Location, MeshError};
use super::{fan, lines, Ctx, Raw};

pub(crate) fn read(ctx: &Ctx, data: &[u8]) -> Result<Raw, MeshError> {
    let mut vertices: Vec<Point3<f64>> = Vec::with_capacity(data.len() / 80);
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(data.len() / 40);
    let mut polygon: Vec<u32> = Vec::with_capacity(8);
    // Largest positive index that referred past the vertices defined so far, and its line: legal
    // if the vertex is defined later in the file, checked at the end.
    let mut forward: Option<(i64, usize)> = None;
    let mut unknown: Option<(String, usize, usize)> = None;

    for (line_no, line) in lines(ctx, data) {
        let line = line?;
        // A `#` starts a comment; not searched for per line (it costs a scan of every line):
        // statements stop at a token starting with `#`.
        let mut tok = line.split_ascii_whitespace();
        let Some(word) = tok.next().filter(|w| !w.starts_with('#')) else {
            continue;
        };
        let at = Location::Line(line_no);
        match word {
            "v" => {
                let mut c = [0.0; 3];
                for x in &mut c {
                    let t = tok
                        .next()
                        .ok_or_else(|| ctx.parse(at, "`v` needs 3 coordinates"))?;
                    *x = t
                        .parse()
                        .map_err(|_| ctx.parse(at, format!("bad coordinate {t:?}")))?;
                }
                vertices.push(Point3::from(c));
            }
            "f" | "fo" => {
                polygon.clear();
                let n = vertices.len();
                for t in tok.take_while(|t| !t.starts_with('#')) {
                    let v = t.split('/').next().unwrap_or(t);
                    let i: i64 = v
                        .parse()
                        .map_err(|_| ctx.parse(at, format!("bad face corner {t:?}")))?;
                    let index = match i {
                        0 => return Err(ctx.parse(at, "face index 0 (OBJ indices start at 1)")),
                        i if i < 0 => {
                            let k = n as i64 + i;
                            if k < 0 {
                                return Err(ctx.out_of_range(at, i, n));
                            }
                            k
                        }
                        i => {
                            if i > n as i64 && forward.is_none_or(|(f, _)| i > f) {
                                forward = Some((i, line_no));
                            }
                            i - 1
                        }
                    };
                    let index = u32::try_from(index).map_err(|_| ctx.out_of_range(at, i, n))?;
                    polygon.push(index);
                }
                if polygon.len() < 3 {
                    return Err(ctx.parse(
                        at,
                        format!("face has {} corners, needs at least 3", polygon.len()),
                    ));
                }
                fan(&polygon, &mut triangles);
                ctx.check_size(triangles.len() as u64)?;
            }
            "vt" | "vn" | "vp" | "o" | "g" | "s" | "usemtl" | "mtllib" | "l" | "p" => {}
            other => match &mut unknown {
                Some((_, _, count)) => *count += 1,
                None => unknown = Some((other.to_string(), line_no, 1)),
            },
        }
    }
    if let Some((i, line_no)) = forward {
        if i > vertices.len() as i64 {
            return Err(ctx.out_of_range(Location::Line(line_no), i, vertices.len()));
        }
    }
    let mut warnings = Vec::new();
    if let Some((word, line_no, count)) = unknown {
        warnings.push(format!(
            "OBJ: {count} unsupported statements ignored (first {word:?} at line {line_no})"
        ));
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
            path: Path::new("t.obj"),
            max_triangles: 100,
        }
    }

    #[test]
    fn corners_negative_indices_and_fans() {
        let src = "# c\nmtllib a.mtl\no x\nv 0 0 0\nv 1 0 0 1.0\nv 1 1 0 0.5 0.5 0.5\nv 0 1 0\nvt 0 0\nvn 0 0 1\n\
                   g g1\ns off\nusemtl m\nf 1/1/1 2/1/1 3//1 4\r\nf -4 -2 -1 # tail\n";
        let r = read(&ctx(), src.as_bytes()).unwrap();
        assert_eq!(r.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 2, 3]]);
        assert_eq!(r.vertices[2], Point3::new(1.0, 1.0, 0.0));
        assert!(r.warnings.is_empty());
    }

    #[test]
    fn forward_references_are_legal() {
        let r = read(&ctx(), b"f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap();
        assert_eq!(r.triangles, vec![[0, 1, 2]]);
    }

    #[test]
    fn errors_name_line_and_index() {
        let e = read(&ctx(), b"v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 12\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.obj: line 5: face index 12 out of range (3 vertices)"
        );
        let e = read(&ctx(), b"v 0 0 0\nf 1 -2 -1\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.obj: line 2: face index -2 out of range (1 vertices)"
        );
        let e = read(&ctx(), b"v 0 0\n").unwrap_err();
        assert_eq!(e.to_string(), "t.obj: line 1: `v` needs 3 coordinates");
        assert_eq!(
            read(&ctx(), b"v 0 0 0\nf 1 0 1\n").unwrap_err().kind(),
            "parse"
        );
        assert_eq!(
            read(&ctx(), b"v 0 0 0\nf 1 1\n").unwrap_err().kind(),
            "parse"
        );
    }

    #[test]
    fn nan_is_read_for_validation_to_reject() {
        let r = read(&ctx(), b"v nan 0 0\n").unwrap();
        assert!(r.vertices[0].x.is_nan());
    }

    #[test]
    fn unknown_statements_warn_once() {
        let r = read(&ctx(), b"cstype bspline\ndeg 3\nv 0 0 0\n").unwrap();
        assert_eq!(
            r.warnings,
            vec!["OBJ: 2 unsupported statements ignored (first \"cstype\" at line 1)"]
        );
    }

    #[test]
    fn too_many_triangles() {
        let mut src = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\n");
        for _ in 0..101 {
            src.push_str("f 1 2 3\n");
        }
        assert_eq!(
            read(&ctx(), src.as_bytes()).unwrap_err().kind(),
            "too_large"
        );
    }
}
