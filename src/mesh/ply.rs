//! PLY (Stanford polygon file format) reader: ASCII, binary little endian, binary big endian.
//!
//! Reference: Greg Turk, *The PLY Polygon File Format* (1994), and the extended type names
//! (`int8`…`float64`) of later tools (VTK, Open3D, trimesh). The header declares elements in file
//! order, each with scalar properties (`property <type> <name>`) and list properties
//! (`property list <count type> <item type> <name>`). We read:
//! - `element vertex`: its `x`, `y`, `z` properties, of any numeric type; other properties
//!   (normals, colours, …) are skipped;
//! - `element face`: its `vertex_indices` (or `vertex_index`) list of any integer types; polygons are
//!   fan-triangulated; other properties are skipped;
//! - every other element (edges, materials, …) is skipped, lists included.
//!
//! Hand-written rather than `ply-rs`: that crate is unmaintained and its errors carry neither a
//! line nor a byte offset; a truncated binary body must say where the data ends.

use nalgebra::Point3;

use super::error::{Location, MeshError};
use super::{fan, Ctx, Raw};

/// Scalar types of PLY.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Debug)]
enum Property {
    Scalar {
        ty: Scalar,
        name: String,
    },
    List {
        count: Scalar,
        item: Scalar,
        name: String,
    },
}

#[derive(Debug)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Property>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

/// What each property of the vertex or face element is for.
#[derive(Clone, Copy, PartialEq)]
enum Role {
    Skip,
    Coord(usize),
    Indices,
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Byte offset of the body.
    body: usize,
    /// Number of header lines (the body's first line is `lines + 1`).
    lines: usize,
}

pub(crate) fn read(ctx: &Ctx, data: &[u8]) -> Result<Raw, MeshError> {
    let header = parse_header(ctx, data)?;
    let n_vertices = header
        .elements
        .iter()
        .find(|e| e.name == "vertex")
        .map_or(0, |e| e.count);
    let n_faces = header
        .elements
        .iter()
        .find(|e| e.name == "face")
        .map_or(0, |e| e.count);
    ctx.check_size(n_faces)?;
    // Every vertex and face takes at least one byte: bound preallocation by the body's size.
    let body_len = (data.len() - header.body) as u64;
    let mut out = Raw {
        vertices: Vec::with_capacity(n_vertices.min(body_len) as usize),
        triangles: Vec::with_capacity(n_faces.min(body_len) as usize),
        warnings: Vec::new(),
    };
    let roles: Vec<Vec<Role>> = header.elements.iter().map(roles).collect();
    for (e, r) in header.elements.iter().zip(&roles) {
        if e.name == "vertex" && !(0..3).all(|k| r.contains(&Role::Coord(k))) {
            return Err(ctx.parse(Location::Line(1), "PLY vertex element lacks one of x, y, z"));
        }
        if e.name == "face" && !r.contains(&Role::Indices) {
            return Err(ctx.parse(
                Location::Line(1),
                "PLY face element has no vertex_indices list",
            ));
        }
    }
    let summary = format!("header says {n_vertices} vertices and {n_faces} faces");
    match header.encoding {
        Encoding::Ascii => read_ascii(ctx, data, &header, &roles, n_vertices, &summary, &mut out)?,
        enc => read_binary(
            ctx,
            data,
            &header,
            &roles,
            n_vertices,
            enc == Encoding::Big,
            &summary,
            &mut out,
        )?,
    }
    Ok(out)
}

fn roles(e: &Element) -> Vec<Role> {
    e.props
        .iter()
        .map(|p| match (e.name.as_str(), p) {
            ("vertex", Property::Scalar { name, .. }) => match name.as_str() {
                "x" => Role::Coord(0),
                "y" => Role::Coord(1),
                "z" => Role::Coord(2),
                _ => Role::Skip,
            },
            ("face", Property::List { name, .. })
                if name == "vertex_indices" || name == "vertex_index" =>
            {
                Role::Indices
            }
            _ => Role::Skip,
        })
        .collect()
}

fn parse_header(ctx: &Ctx, data: &[u8]) -> Result<Header, MeshError> {
    let mut pos = 0;
    let mut line_no = 0;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let rest = &data[pos..];
        let Some(end) = rest.iter().position(|&b| b == b'\n') else {
            return Err(ctx.truncated(
                "PLY",
                format!("header has no `end_header` ({} lines)", line_no),
            ));
        };
        line_no += 1;
        pos += end + 1;
        let at = Location::Line(line_no);
        let raw = &rest[..end];
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        let line = std::str::from_utf8(raw).map_err(|_| ctx.parse(at, "PLY header is not text"))?;
        let mut tok = line.split_ascii_whitespace();
        let word = tok.next().unwrap_or("");
        if line_no == 1 {
            if word != "ply" {
                return Err(ctx.parse(at, "not a PLY file: first line is not `ply`"));
            }
            continue;
        }
        match word {
            "format" => {
                encoding = Some(match tok.next() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::Little,
                    Some("binary_big_endian") => Encoding::Big,
                    other => return Err(ctx.parse(at, format!("unknown PLY format {other:?}"))),
                });
            }
            "comment" | "obj_info" | "" => {}
            "element" => {
                let name = tok
                    .next()
                    .ok_or_else(|| ctx.parse(at, "element without a name"))?;
                let count = tok.next().and_then(|c| c.parse().ok()).ok_or_else(|| {
                    ctx.parse(at, format!("element {name:?} without a valid count"))
                })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    props: Vec::new(),
                });
            }
            "property" => {
                let e = elements
                    .last_mut()
                    .ok_or_else(|| ctx.parse(at, "property before any element"))?;
                let ty = |t: Option<&str>| {
                    t.and_then(Scalar::parse).ok_or_else(|| {
                        ctx.parse(at, format!("unknown PLY type {:?}", t.unwrap_or("")))
                    })
                };
                let first = tok.next();
                let prop = if first == Some("list") {
                    let count = ty(tok.next())?;
                    let item = ty(tok.next())?;
                    if !count.is_integer() {
                        return Err(ctx.parse(at, "list count type must be an integer type"));
                    }
                    let name = tok
                        .next()
                        .ok_or_else(|| ctx.parse(at, "property without a name"))?;
                    if (name == "vertex_indices" || name == "vertex_index") && !item.is_integer() {
                        return Err(ctx.parse(at, format!("{name} must have an integer type")));
                    }
                    Property::List {
                        count,
                        item,
                        name: name.to_string(),
                    }
                } else {
                    let ty = ty(first)?;
                    let name = tok
                        .next()
                        .ok_or_else(|| ctx.parse(at, "property without a name"))?;
                    Property::Scalar {
                        ty,
                        name: name.to_string(),
                    }
                };
                e.props.push(prop);
            }
            "end_header" => break,
            other => return Err(ctx.parse(at, format!("unexpected {other:?} in PLY header"))),
        }
    }
    let encoding =
        encoding.ok_or_else(|| ctx.parse(Location::Line(2), "PLY header has no `format` line"))?;
    Ok(Header {
        encoding,
        elements,
        body: pos,
        lines: line_no,
    })
}

/// Whitespace-separated tokens of the ASCII body, with their line numbers.
struct Tokens<'a> {
    lines: std::iter::Enumerate<std::str::Split<'a, char>>,
    current: std::str::SplitAsciiWhitespace<'a>,
    line: usize,
    first_line: usize,
}

impl<'a> Tokens<'a> {
    fn next(&mut self) -> Option<&'a str> {
        loop {
            if let Some(t) = self.current.next() {
                return Some(t);
            }
            let (i, l) = self.lines.next()?;
            self.line = self.first_line + i;
            self.current = l.split_ascii_whitespace();
        }
    }
}

fn read_ascii(
    ctx: &Ctx,
    data: &[u8],
    header: &Header,
    roles: &[Vec<Role>],
    n_vertices: u64,
    summary: &str,
    out: &mut Raw,
) -> Result<(), MeshError> {
    // The body is checked as UTF-8 once; a bad byte is reported with its line.
    let body = &data[header.body..];
    let text = std::str::from_utf8(body).map_err(|e| {
        let line = header.lines
            + 1
            + body[..e.valid_up_to()]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
        ctx.parse(Location::Line(line), "not UTF-8 text")
    })?;
    // A final newline ends the last line; it does not start another one.
    let split = text.strip_suffix('\n').unwrap_or(text).split('\n');
    let mut tokens = Tokens {
        lines: split.enumerate(),
        current: "".split_ascii_whitespace(),
        line: header.lines,
        first_line: header.lines + 1,
    };
    let mut polygon: Vec<u32> = Vec::with_capacity(8);
    for (e, roles) in header.elements.iter().zip(roles) {
        for instance in 0..e.count {
            let mut c = [0.0f64; 3];
            for (p, role) in e.props.iter().zip(roles) {
                let mut next = |what: &str| -> Result<(&str, Location), MeshError> {
                    match tokens.next() {
                        Some(t) => Ok((t, Location::Line(tokens.line))),
                        None => Err(ctx.truncated(
                            "ASCII PLY",
                            format!(
                                "{summary}, data ends at line {} inside {} {instance} ({what})",
                                tokens.line, e.name
                            ),
                        )),
                    }
                };
                match (p, *role) {
                    (Property::Scalar { name, .. }, role) => {
                        let (t, at) = next(name)?;
                        let v: f64 = t
                            .parse()
                            .map_err(|_| ctx.parse(at, format!("bad {name} value {t:?}")))?;
                        if let Role::Coord(k) = role {
                            c[k] = v;
                        }
                    }
                    (Property::List { name, .. }, role) => {
                        let (t, mut at) = next(name)?;
                        let k: usize = t
                            .parse()
                            .map_err(|_| ctx.parse(at, format!("bad {name} count {t:?}")))?;
                        polygon.clear();
                        for _ in 0..k {
                            let (t, here) = next(name)?;
                            at = here;
                            if role == Role::Indices {
                                let i: i64 = t.parse().map_err(|_| {
                                    ctx.parse(at, format!("bad vertex index {t:?}"))
                                })?;
                                if i < 0 || i as u64 >= n_vertices {
                                    return Err(ctx.out_of_range(at, i, n_vertices as usize));
                                }
                                polygon.push(i as u32);
                            }
                        }
                        if role == Role::Indices {
                            face(ctx, at, &polygon, out)?;
                        }
                    }
                }
            }
            if e.name == "vertex" {
                out.vertices.push(Point3::from(c));
            }
        }
    }
    Ok(())
}

/// Appends a face's fan; rejects faces with fewer than 3 corners.
fn face(ctx: &Ctx, at: Location, polygon: &[u32], out: &mut Raw) -> Result<(), MeshError> {
    if polygon.len() < 3 {
        return Err(ctx.parse(
            at,
            format!("face has {} corners, needs at least 3", polygon.len()),
        ));
    }
    fan(polygon, &mut out.triangles);
    ctx.check_size(out.triangles.len() as u64)
}

/// Reads one scalar at `pos` as f64 (exact for every PLY integer type).
fn scalar(b: &[u8], ty: Scalar, big: bool) -> f64 {
    macro_rules! get {
        ($t:ty, $n:expr) => {{
            let a: [u8; $n] = b[..$n].try_into().expect("length checked");
            if big {
                <$t>::from_be_bytes(a)
            } else {
                <$t>::from_le_bytes(a)
            }
        }};
    }
    match ty {
        Scalar::I8 => f64::from(b[0] as i8),
        Scalar::U8 => f64::from(b[0]),
        Scalar::I16 => f64::from(get!(i16, 2)),
        Scalar::U16 => f64::from(get!(u16, 2)),
        Scalar::I32 => f64::from(get!(i32, 4)),
        Scalar::U32 => f64::from(get!(u32, 4)),
        Scalar::F32 => f64::from(get!(f32, 4)),
        Scalar::F64 => get!(f64, 8),
    }
}

#[allow(clippy::too_many_arguments)]
fn read_binary(
    ctx: &Ctx,
    data: &[u8],
    header: &Header,
    roles: &[Vec<Role>],
    n_vertices: u64,
    big: bool,
    summary: &str,
    out: &mut Raw,
) -> Result<(), MeshError> {
    let format = if big {
        "binary big-endian PLY"
    } else {
        "binary little-endian PLY"
    };
    let mut pos = header.body;
    let mut polygon: Vec<u32> = Vec::with_capacity(8);
    for (e, roles) in header.elements.iter().zip(roles) {
        for instance in 0..e.count {
            let mut c = [0.0f64; 3];
            for (p, role) in e.props.iter().zip(roles) {
                let take = |pos: &mut usize, n: usize, what: &str| -> Result<usize, MeshError> {
                    if data.len() - *pos < n {
                        return Err(ctx.truncated(
                            format,
                            format!(
                                "{summary}, data ends at byte {} inside {} {instance} ({what})",
                                data.len(),
                                e.name
                            ),
                        ));
                    }
                    let start = *pos;
                    *pos += n;
                    Ok(start)
                };
                match (p, *role) {
                    (Property::Scalar { ty, name }, role) => {
                        let at = take(&mut pos, ty.size(), name)?;
                        if let Role::Coord(k) = role {
                            c[k] = scalar(&data[at..], *ty, big);
                        }
                    }
                    (Property::List { count, item, name }, role) => {
                        let at = take(&mut pos, count.size(), name)?;
                        let k = scalar(&data[at..], *count, big);
                        if k < 0.0 {
                            return Err(ctx.parse(
                                Location::Byte(at as u64),
                                format!("negative {name} count {k}"),
                            ));
                        }
                        let k = k as usize;
                        let start = take(&mut pos, k.saturating_mul(item.size()), name)?;
                        if role == Role::Indices {
                            polygon.clear();
                            for j in 0..k {
                                let off = start + j * item.size();
                                let i = scalar(&data[off..], *item, big);
                                if i < 0.0 || i >= n_vertices as f64 {
                                    return Err(ctx.out_of_range(
                                        Location::Byte(off as u64),
                                        i as i64,
                                        n_vertices as usize,
                                    ));
                                }
                                polygon.push(i as u32);
                            }
                            face(ctx, Location::Byte(at as u64), &polygon, out)?;
                        }
                    }
                }
            }
            if e.name == "vertex" {
                out.vertices.push(Point3::from(c));
            }
        }
    }
    if pos < data.len() {
        out.warnings.push(format!(
            "{format}: {} bytes after the last element, ignored",
            data.len() - pos
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn ctx() -> Ctx<'static> {
        Ctx {
            path: Path::new("t.ply"),
            max_triangles: 100,
        }
    }

    const ASCII: &str = "ply\nformat ascii 1.0\ncomment c\nelement vertex 4\nproperty float32 x\nproperty float y\n\
        property uchar red\nproperty double z\nelement edge 1\nproperty list uchar int vertex1\n\
        element face 2\nproperty uchar flags\nproperty list uchar uint vertex_index\nend_header\n\
        0 0 7 0\n1 0 7 0\n1 1 7 0.5\n0 1 7 0\n2 0 1\n0 4 0 1 2 3\n1 3 0 2 1\n";

    #[test]
    fn ascii_with_extra_properties_and_elements() {
        let r = read(&ctx(), ASCII.as_bytes()).unwrap();
        assert_eq!(r.vertices[2], Point3::new(1.0, 1.0, 0.5));
        assert_eq!(r.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 2, 1]]);
    }

    #[test]
    fn ascii_errors() {
        let cut = &ASCII[..ASCII.len() - 8];
        let e = read(&ctx(), cut.as_bytes()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.ply: truncated ASCII PLY: header says 4 vertices and 2 faces, data ends at line 21 inside face 1 (vertex_index)"
        );
        let bad = ASCII.replace("1 3 0 2 1", "1 3 0 2 4");
        assert_eq!(
            read(&ctx(), bad.as_bytes()).unwrap_err().to_string(),
            "t.ply: line 21: face index 4 out of range (4 vertices)"
        );
        assert_eq!(read(&ctx(), b"plx\n").unwrap_err().kind(), "parse");
        let huge = ASCII.replace("element face 2", "element face 2000");
        assert_eq!(
            read(&ctx(), huge.as_bytes()).unwrap_err().kind(),
            "too_large"
        );
    }

    fn binary(big: bool) -> Vec<u8> {
        let enc = if big {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        };
        let mut b = format!(
            "ply\r\nformat {enc} 1.0\r\nelement vertex 3\r\nproperty double x\r\nproperty short y\r\n\
             property float z\r\nproperty list uchar uchar junk\r\nelement face 1\r\n\
             property list uchar ushort vertex_indices\r\nend_header\r\n"
        )
        .into_bytes();
        let e16 = |v: i16| {
            if big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            }
        };
        for (x, y, z) in [(0.25f64, 0i16, 0.0f32), (1.0, -2, 0.0), (0.0, 1, 3.5)] {
            b.extend(if big {
                x.to_be_bytes()
            } else {
                x.to_le_bytes()
            });
            b.extend(e16(y));
            b.extend(if big {
                z.to_be_bytes()
            } else {
                z.to_le_bytes()
            });
            b.extend([2u8, 9, 9]);
        }
        b.push(3);
        for i in [0u16, 1, 2] {
            b.extend(if big {
                i.to_be_bytes()
            } else {
                i.to_le_bytes()
            });
        }
        b
    }

    #[test]
    fn binary_both_endians() {
        for big in [false, true] {
            let r = read(&ctx(), &binary(big)).unwrap();
            assert_eq!(
                r.vertices,
                vec![
                    Point3::new(0.25, 0.0, 0.0),
                    Point3::new(1.0, -2.0, 0.0),
                    Point3::new(0.0, 1.0, 3.5)
                ]
            );
            assert_eq!(r.triangles, vec![[0, 1, 2]]);
        }
    }

    #[test]
    fn binary_truncated_names_the_byte() {
        let mut b = binary(false);
        b.truncate(b.len() - 3);
        let e = read(&ctx(), &b).unwrap_err();
        assert_eq!(e.kind(), "truncated");
        assert!(
            e.to_string()
                .contains(&format!("data ends at byte {} inside face 0", b.len())),
            "{e}"
        );
    }
}
