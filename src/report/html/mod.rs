//! The HTML review reports: one self-contained file per part ([`part_report`]), per library
//! ([`library_report`]) and per feeder-design sweep ([`sweep_report`]), with inline CSS and SVG
//! (nothing is fetched when the page is viewed) and a print layout for a signed review document.
//! This module holds what the three share: the page, its style and the tagging of numbers.
//!
//! Every number shown that comes from a document is written as
//! `<data value="…" data-path="/json/pointer">shown</data>`: `value` is the field's exact value,
//! `data-path` its JSON pointer in the document the report is a view of (the
//! [`crate::analysis::ReviewDocument`] of `report --json` for a part, a row file's row for a library), and
//! `data-unit="deg"` marks a radian field shown in degrees. A test reads them back. The page is
//! also well-formed XML (XHTML syntax), so every embedded SVG is well-formed XML.

mod library;
mod part;
mod sweep;

pub use library::{library_report, parts_dir, verdict_of, write_library_report, LibraryPart};
pub use part::{part_report, part_report_analyzer, part_report_name};
pub use sweep::sweep_report;

use std::fmt::Write;

use crate::hull::FaceId;

use super::figure::FigureError;

/// The stylesheet: readable on screen, one column and no page breaks inside a figure in print.
const STYLE: &str = "
body { font-family: system-ui, -apple-system, 'Segoe UI', sans-serif; margin: 1.5em auto;
  max-width: 1100px; color: #1b1b1b; line-height: 1.4; padding: 0 1em; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; } h2 { font-size: 1.2em; margin-top: 1.6em;
  border-bottom: 1px solid #ccc; } h3 { font-size: 1.0em; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }
th { background: #f0f0f0; } td.l, th.l { text-align: left; }
.figs { display: flex; flex-wrap: wrap; gap: 8px; }
figure { margin: 0; border: 1px solid #ddd; padding: 4px; break-inside: avoid; width: min-content; }
figcaption { font-size: 0.8em; color: #444; min-width: 160px; }
.note { color: #444; font-size: 0.9em; } .bad { color: #a11; } .good { color: #16612a; }
.verdict { font-size: 1.1em; padding: 0.5em; border: 2px solid #888; display: inline-block; }
.swatch { display: inline-block; width: 1em; height: 1em; border: 1px solid #888;
  vertical-align: middle; }
th.sort { cursor: pointer; }
table.parts td.l:first-child { word-break: break-all; min-width: 14em; }
@media print { body { max-width: none; } .figs { display: block; } figure { display: inline-block; }
  th.sort { cursor: auto; } }
";

/// Sorts a table by the clicked column (numbers by `data-v`, else text). Wrapped in CDATA so
/// that the page stays well-formed XML.
const SORT_SCRIPT: &str = "//<![CDATA[
document.querySelectorAll('th.sort').forEach(function (th) {
  th.addEventListener('click', function () {
    var table = th.closest('table'), body = table.tBodies[0];
    var i = Array.prototype.indexOf.call(th.parentNode.children, th);
    var up = th.getAttribute('data-up') !== '1';
    th.setAttribute('data-up', up ? '1' : '0');
    var rows = Array.prototype.slice.call(body.rows);
    var key = function (r) {
      var c = r.cells[i], v = c.getAttribute('data-v');
      return v !== null && v !== '' ? parseFloat(v) : c.textContent;
    };
    rows.sort(function (a, b) {
      var x = key(a), y = key(b);
      var o = (typeof x === 'number' && typeof y === 'number') ? x - y : String(x).localeCompare(String(y));
      return up ? o : -o;
    });
    rows.forEach(function (r) { body.appendChild(r); });
  });
});
//]]>";

/// Text for HTML (and XML): `&`, `<`, `>` and quotes escaped.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A number shown with `digits` decimals, tagged with its field.
fn num(path: &str, v: f64, digits: usize) -> String {
    format!(
        "<data value=\"{v:?}\" data-path=\"{}\">{v:.digits$}</data>",
        escape(path)
    )
}

/// A quantity that may be tiny (a margin, a tolerance): `digits` decimals, or scientific below
/// 10^-digits, tagged with its field.
fn small(path: &str, v: f64, digits: usize) -> String {
    format!(
        "<data value=\"{v:?}\" data-path=\"{}\">{}</data>",
        escape(path),
        shown(v, digits)
    )
}

/// `v` with `digits` decimals, or in scientific notation when that would show it as zero.
fn shown(v: f64, digits: usize) -> String {
    if v != 0.0 && v.abs() < 10f64.powi(-(digits as i32)) {
        format!("{v:.2e}")
    } else {
        format!("{v:.digits$}")
    }
}

/// A radian field shown in degrees.
fn deg(path: &str, v: f64, digits: usize) -> String {
    format!(
        "<data value=\"{v:?}\" data-path=\"{}\" data-unit=\"deg\">{}</data>",
        escape(path),
        shown(v.to_degrees(), digits)
    )
}

/// An integer field.
fn int(path: &str, v: usize) -> String {
    format!(
        "<data value=\"{v}\" data-path=\"{}\">{v}</data>",
        escape(path)
    )
}

/// An optional field (— when null).
fn opt(path: &str, v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "—".to_string(), |v| num(path, v, digits))
}

/// An optional quantity that may be tiny ([`small`]; — when null).
fn opt_small(path: &str, v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "—".to_string(), |v| small(path, v, digits))
}

/// A face id shown as `F<id>`.
fn face(path: &str, f: FaceId) -> String {
    format!(
        "F<data value=\"{}\" data-path=\"{}\">{}</data>",
        f.0,
        escape(path),
        f.0
    )
}

// The JSON name of a serialisable enum value (its snake_case form), for the submodules.
use crate::output::json_name as name;

/// A figure wrapped with its caption, or the reason it could not be drawn.
fn fig(svg: Result<String, FigureError>, caption: &str) -> String {
    match svg {
        Ok(svg) => format!(
            "<figure>{}<figcaption>{caption}</figcaption></figure>",
            strip_declaration(&svg)
        ),
        Err(e) => format!(
            "<figure><p class=\"bad\">{}</p><figcaption>{caption}</figcaption></figure>",
            escape(&e.to_string())
        ),
    }
}

/// The SVG element alone (an XML declaration is not allowed inside a document).
fn strip_declaration(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    }
}

fn page(title: &str, body: &str, script: bool) -> String {
    let mut s = String::with_capacity(body.len() + 4096);
    s.push_str(
        "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n",
    );
    s.push_str(
        "<meta charset=\"utf-8\" />\n<meta name=\"viewport\" content=\"width=device-width\" />\n",
    );
    let _ = writeln!(s, "<title>{}</title>", escape(title));
    let _ = writeln!(s, "<style>{STYLE}</style>\n</head>\n<body>");
    s.push_str(body);
    if script {
        let _ = writeln!(s, "<script>{SORT_SCRIPT}</script>");
    }
    s.push_str("</body>\n</html>\n");
    s
}

fn holds(b: bool) -> &'static str {
    if b {
        "<span class=\"good\">holds</span>"
    } else {
        "<span class=\"bad\">fails</span>"
    }
}

/// The longest folder prefix (ending in `/`) shared by every path.
fn common_folder<'a>(paths: impl Iterator<Item = &'a str>) -> String {
    let mut prefix: Option<&str> = None;
    for p in paths {
        prefix = Some(match prefix {
            None => p.rfind('/').map_or("", |i| &p[..=i]),
            Some(q) => {
                let n = q
                    .char_indices()
                    .zip(p.chars())
                    .take_while(|((_, a), b)| a == b)
                    .last()
                    .map_or(0, |((i, c), _)| i + c.len_utf8());
                q[..n].rfind('/').map_or("", |i| &q[..=i])
            }
        });
    }
    prefix.unwrap_or("").to_string()
}
