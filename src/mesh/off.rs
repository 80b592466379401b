//! OFF (Object File Format) reader, ASCII.
//!
//! Reference: Geomview manual, section "OFF Files"
//! (<http://www.geomview.org/docs/html/OFF.html>), and the Princeton Shape Benchmark's usage.
//! Layout: an optional header keyword `[ST][C][N]OFF` (texture, colour and normal variants: the
//! extra per-vertex values are ignored), a counts line `vertices faces [edges]` (it may share the
//! header's line), one vertex per line (`x y z …`), one face per line (`k i₀ … i_{k-1}` with 0-based
//! indices, optionally followed by a colour). `#` starts a comment. 4D (`4OFF`), `nOFF` and binary
//! OFF are rejected.
//!
//! Hand-written: no maintained crate reads OFF with line-numbered errors.

use nalgebra::Point3;

use super::error::{Location, MeshError};
use super::{fan, lines, Ctx, Raw};

/// Shortest possible vertex line (`0 0 0\n`), to bound preallocation by the file size.
const MIN_VERTEX_BYTES: usize = 6;
/// Shortest possible triangle line (`3 0 1 2\n`).
const MIN_FACE_BYTES: usize = 8;

enum State {
    Header,
    Counts,
    Vertices,
    Faces,
    Done,
}

pub(crate) fn read(ctx: &Ctx, data: &[u8]) -> Result<Raw, MeshError> {
    let mut state = State::Header;
    let (mut nv, mut nf) = (0usize, 0usize);
    let mut vertices: Vec<Point3<f64>> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut faces_read = 0usize;
    let mut polygon: Vec<u32> = Vec::with_capacity(8);
    let mut last_line = 0;

    for (line_no, line) in lines(ctx, data) {
        last_line = line_no;
        let line = line?;
        let line = line.find('#').map_or(line, |p| &line[..p]);
        let at = Location::Line(line_no);
        let mut tok = line.split_ascii_whitespace().peekable();
        if tok.peek().is_none() {
            continue;
        }
        if let State::Header = state {
            state = State::Counts;
            let first = *tok.peek().expect("non-empty");
            if let Some(prefix) = first.strip_suffix("OFF") {
                if !is_supported_prefix(prefix) {
                    return Err(ctx.parse(at, format!("unsupported OFF variant {first:?}")));
                }
                tok.next();
                if tok.peek() == Some(&"BINARY") {
                    return Err(ctx.parse(at, "binary OFF is not supported"));
                }
                if tok.peek().is_none() {
                    continue;
                }
            }
        }
        match state {
            State::Header => unreachable!("handled above"),
            State::Counts => {
                let mut count = |what: &str| -> Result<usize, MeshError> {
                    let t = tok.next().ok_or_else(|| {
                        ctx.parse(at, format!("counts line lacks the {what} count"))
                    })?;
                    t.parse()
                        .map_err(|_| ctx.parse(at, format!("bad {what} count {t:?}")))
                };
                nv = count("vertex")?;
                nf = count("face")?;
                ctx.check_size(nf as u64)?;
                vertices.reserve(nv.min(data.len() / MIN_VERTEX_BYTES));
                triangles.reserve(nf.min(data.len() / MIN_FACE_BYTES));
                state = if nv > 0 {
                    State::Vertices
                } else if nf > 0 {
                    State::Faces
                } else {
                    State::Done
                };
            }
            State::Vertices => {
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
                if vertices.len() == nv {
                    state = if nf > 0 { State::Faces } else { State::Done };
                }
            }
            State::Faces => {
                let t = tok.next().expect("non-empty");
                let k: usize = t
                    .parse()
                    .map_err(|_| ctx.parse(at, format!("bad corner count {t:?}")))?;
                if k < 3 {
                    return Err(ctx.parse(at, format!("face has {k} corners, needs at least 3")));
                }
                polygon.clear();
                for _ in 0..k {
                    let t = tok.next().ok_or_else(|| {
                        ctx.parse(
                            at,
                            format!("face announces {k} corners, has {}", polygon.len()),
                        )
                    })?;
                    let i: i64 = t
                        .parse()
                        .map_err(|_| ctx.parse(at, format!("bad face index {t:?}")))?;
                    if i < 0 || i >= nv as i64 {
                        return Err(ctx.out_of_range(at, i, nv));
                    }
                    polygon.push(i as u32);
                }
                fan(&polygon, &mut triangles);
                ctx.check_size(triangles.len() as u64)?;
                faces_read += 1;
                if faces_read == nf {
                    state = State::Done;
                }
            }
            // Edges and trailing data carry nothing we use.
            State::Done => break,
        }
    }
    match state {
        State::Done => Ok(Raw { vertices, triangles, warnings: Vec::new() }),
        State::Header | State::Counts => Err(ctx.truncated("OFF", "no counts line".to_string())),
        State::Vertices | State::Faces => Err(ctx.truncated(
            "OFF",
            format!(
                "header says {nv} vertices and {nf} faces, file ends at line {last_line} after {} vertices and {faces_read} faces",
                vertices.len()
            ),
        )),
    }
}

/// `[ST][C][N]` in this order, each optional.
fn is_supported_prefix(prefix: &str) -> bool {
    let p = prefix.strip_prefix("ST").unwrap_or(prefix);
    let p = p.strip_prefix('C').unwrap_or(p);
    let p = p.strip_prefix('N').unwrap_or(p);
    p.is_empty()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn ctx() -> Ctx<'static> {
        Ctx {
            path: Path::new("t.off"),
            max_triangles: 100,
        }
    }

    #[test]
    fn variants_comments_and_colours() {
        let src = "COFF # coloured\n# counts next\n4 2 0\n0 0 0 1 0 0 1\n1 0 0 1 0 0 1\n\n1 1 0 1 0 0 1\n0 1 0 1 0 0 1\n4 0 1 2 3 255 0 0\n3 0 2 1\n";
        let r = read(&ctx(), src.as_bytes()).unwrap();
        assert_eq!(r.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 2, 1]]);
        let r = read(&ctx(), b"OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
        assert_eq!(r.vertices.len(), 3);
        let r = read(&ctx(), b"3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
        assert_eq!(r.triangles.len(), 1);
    }

    #[test]
    fn errors() {
        let e = read(&ctx(), b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.off: line 6: face index 9 out of range (3 vertices)"
        );
        let e = read(&ctx(), b"OFF\n3 1 0\n0 0 0\n1 0 0\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.off: truncated OFF: header says 3 vertices and 1 faces, file ends at line 4 after 2 vertices and 0 faces"
        );
        assert_eq!(read(&ctx(), b"4OFF\n").unwrap_err().kind(), "parse");
        assert_eq!(
            read(&ctx(), b"OFF\n3 1000 0\n").unwrap_err().kind(),
            "too_large"
        );
        assert_eq!(
            read(&ctx(), b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n")
                .unwrap_err()
                .kind(),
            "parse"
        );
    }
}
