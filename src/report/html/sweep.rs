//! The sweep report: every feeder design over a part library.

use std::fmt::Write;

use crate::report::figure;
use crate::sweep::SweepReport;

use super::{common_folder, escape, fig, int, name, opt, page, small};

/// The sweep report: the design table (every design's counts, orientable fractions, plan length
/// and margin quantiles and the paper's Theorem), a chart of the orientable fraction per design,
/// and a sortable table of every part under every design. Numbers point into the `sweep --json`
/// document.
pub fn sweep_report(title: &str, sweep: &SweepReport) -> String {
    let mut b = String::new();
    let _ = writeln!(b, "<h1>Feeder-design sweep: {}</h1>", escape(title));
    let _ = writeln!(
        b,
        "<p class=\"note\">Every design was run on every part: {} designs, {} parts. \
         <i>Orientable</i> counts verified plans into one pose (<i>unique</i>) and into one pose up \
         to the part's symmetry, over the parts analysed (not rejected). Margins are the joint jaw \
         margin (degrees) and the centre-of-mass margin over the part's diagonal of the found \
         plans; the Theorem column is the mean fraction of α_T at which the paper's Theorem holds \
         at the design's tilt limit.</p>",
        sweep.designs.len(),
        sweep.parts.len()
    );
    b.push_str(
        "<table><thead><tr><th class=\"l\">design</th><th>parts</th><th>rejected</th>\
         <th>unique</th><th>up to symmetry</th><th>not orientable</th><th>budget exhausted</th>\
         <th>orientable</th><th>median length</th><th>p90 length</th><th>median jaw margin (°)</th>\
         <th>median COM margin</th><th>Theorem (α_T share)</th></tr></thead><tbody>\n",
    );
    for (i, d) in sweep.designs.iter().enumerate() {
        let at = |x: &str| format!("/designs/{i}/{x}");
        let q = |x: &str,
                 v: &Option<crate::batch::Quantiles>,
                 f: fn(&crate::batch::Quantiles) -> f64,
                 digits| {
            v.as_ref()
                .map_or("—".into(), |v| small(&at(x), f(v), digits))
        };
        let _ =
            writeln!(
            b,
            "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(&d.design.name),
            int(&at("parts"), d.parts),
            int(&at("rejected"), d.rejected),
            int(&at("unique"), d.unique),
            int(&at("up_to_symmetry"), d.up_to_symmetry),
            int(&at("not_orientable"), d.not_orientable),
            int(&at("budget_exhausted"), d.budget_exhausted),
            opt(&at("fraction_orientable"), d.fraction_orientable, 3),
            q("length/median", &d.length, |q| q.median, 1),
            q("length/p90", &d.length, |q| q.p90, 1),
            q("angle_margin_deg/median", &d.angle_margin_deg, |q| q.median, 3),
            q("com_margin_rel/median", &d.com_margin_rel, |q| q.median, 4),
            opt(&at("mean_alpha_t_fraction"), d.mean_alpha_t_fraction, 3),
        );
    }
    b.push_str("</tbody></table>\n<div class=\"figs\">");
    let bars: Vec<(String, f64, f64)> = sweep
        .designs
        .iter()
        .map(|d| {
            let analysed = (d.parts - d.rejected).max(1) as f64;
            (
                d.design.name.clone(),
                d.unique as f64 / analysed,
                d.up_to_symmetry as f64 / analysed,
            )
        })
        .collect();
    b.push_str(&fig(
        figure::design_bars(&bars),
        "Share of the analysed parts each design orients: into one pose (dark) and up to the \
         part's symmetry (light).",
    ));
    b.push_str("</div>\n<h2>Parts</h2><p class=\"note\">Per part and design: the plan status and \
        length (— without a plan). Click a column heading to sort.</p>\n<table class=\"parts\"><thead><tr>\
        <th class=\"l sort\">part</th>");
    for d in &sweep.designs {
        let _ = write!(b, "<th class=\"sort\">{}</th>", escape(&d.design.name));
    }
    b.push_str("</tr></thead><tbody>\n");
    let prefix = common_folder(sweep.parts.iter().map(|p| p.path.as_str()));
    for (pi, p) in sweep.parts.iter().enumerate() {
        let _ = write!(
            b,
            "<tr><td class=\"l\">{}</td>",
            escape(p.path.get(prefix.len()..).unwrap_or(&p.path))
        );
        for (di, _) in sweep.designs.iter().enumerate() {
            let cell = p.cells.get(di);
            let status = match (cell.and_then(|c| c.status), &p.error) {
                (Some(s), _) => name(&s),
                (None, Some(e)) => e.kind.clone(),
                (None, None) => "planner_error".into(),
            };
            let length = cell.and_then(|c| c.length);
            let _ = write!(
                b,
                "<td data-v=\"{}\">{}{}</td>",
                length.map_or(String::new(), |l| l.to_string()),
                escape(&status),
                length.map_or(String::new(), |l| format!(
                    ", {}",
                    int(&format!("/parts/{pi}/cells/{di}/length"), l)
                ))
            );
        }
        b.push_str("</tr>\n");
    }
    b.push_str("</tbody></table>\n");
    page(&format!("sensorless sweep: {title}"), &b, true)
}
