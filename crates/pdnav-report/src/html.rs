//! The report as one self-contained HTML file: inline CSS and SVG, no scripts, no external
//! resources, so it can be mailed, archived or opened offline.

use std::fmt::Write;

use crate::figures::{embedding_scatter, metric_vs_steps, trajectory_overlay, Metric, Quantity};
use crate::schema::EvalReport;
use crate::svg::escape;
use crate::tables::{tables, Row, Table};

const STYLE: &str = "body{font-family:sans-serif;margin:2em auto;max-width:1400px;padding:0 1em;color:#222}\
h1{font-size:1.6em}h2{font-size:1.25em;margin-top:2em;border-bottom:1px solid #ccc}\
dl.meta{display:grid;grid-template-columns:max-content auto;gap:.2em 1em}dl.meta dt{font-weight:bold}\
dl.meta dd{margin:0}table{border-collapse:collapse;margin:.5em 0 1.5em;font-size:.9em}\
caption{caption-side:top;text-align:left;font-size:.85em;color:#555;padding:.3em 0;max-width:60em}\
th,td{padding:.25em .6em;border-bottom:1px solid #ddd;white-space:nowrap}th{background:#f3f3f3}\
td.num{text-align:right;font-variant-numeric:tabular-nums}tr.section th{text-align:left;background:#fafafa;font-style:italic}\
.figures{display:flex;flex-wrap:wrap;gap:1em}figure{margin:0}figcaption{font-size:.8em;color:#555;max-width:420px}\
nav ul{columns:2}";

/// The whole report as HTML.
pub fn render_html(report: &EvalReport) -> String {
    let all_tables = tables(report);
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n",
        escape(&report.title)
    );
    let _ = writeln!(s, "<h1>{}</h1>", escape(&report.title));
    let protocol = if report.protocol_source.is_empty() {
        report.protocol.clone()
    } else {
        format!("{} ({})", report.protocol, report.protocol_source)
    };
    let _ = writeln!(s, "<dl class=\"meta\">");
    for (k, v) in [
        ("Created", report.created.as_str()),
        ("Model", report.model.name.as_str()),
        ("Protocol", protocol.as_str()),
        ("Alignment", report.alignment.as_str()),
        ("Orientation", report.orientation_source.as_str()),
        ("Aggregation", report.aggregation.describe().as_str()),
    ] {
        let _ = writeln!(s, "<dt>{k}</dt><dd>{}</dd>", escape(v));
    }
    let _ = writeln!(s, "</dl>");

    let _ = writeln!(s, "<nav><ul>");
    for t in &all_tables {
        let _ = writeln!(s, "<li><a href=\"#{}\">{}</a></li>", t.id, escape(&t.title));
    }
    let _ = writeln!(s, "</ul></nav>");

    let (appendix, main): (Vec<&Table>, Vec<&Table>) = all_tables
        .iter()
        .partition(|t| t.id.starts_with("sequences-"));
    for t in main {
        s.push_str(&render_table(t));
        if t.id == "steps" {
            s.push_str(&steps_figures(report));
        }
    }
    s.push_str(&overlay_figures(report));
    if !report.embeddings.is_empty() {
        let _ = writeln!(
            s,
            "<h2 id=\"embeddings\">Embeddings</h2>\n<div class=\"figures\">"
        );
        for e in &report.embeddings {
            let _ = writeln!(
                s,
                "<figure>{}<figcaption>{}: {} points; {}</figcaption></figure>",
                embedding_scatter(e),
                escape(&e.title),
                e.points.len(),
                escape(&e.method.describe())
            );
        }
        let _ = writeln!(s, "</div>");
    }
    for t in appendix {
        s.push_str(&render_table(t));
    }
    if !report.notes.is_empty() {
        let _ = writeln!(s, "<h2 id=\"notes\">Notes</h2>\n<ul>");
        for n in &report.notes {
            let _ = writeln!(s, "<li>{}</li>", escape(n));
        }
        let _ = writeln!(s, "</ul>");
    }
    s.push_str("</body>\n</html>\n");
    s
}

/// One table with its title as a heading and its caption.
pub fn render_table(table: &Table) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<h2 id=\"{}\">{}</h2>", table.id, escape(&table.title));
    let _ = writeln!(s, "<table>\n<caption>{}</caption>", escape(&table.caption));
    s.push_str("<thead><tr>");
    for h in &table.header {
        let _ = write!(s, "<th>{}</th>", escape(h));
    }
    s.push_str("</tr></thead>\n<tbody>\n");
    for row in &table.rows {
        match row {
            Row::Section(title) => {
                let _ = writeln!(
                    s,
                    "<tr class=\"section\"><th colspan=\"{}\">{}</th></tr>",
                    table.header.len(),
                    escape(title)
                );
            }
            Row::Cells(cells) => {
                s.push_str("<tr>");
                for (i, c) in cells.iter().enumerate() {
                    let class = if i < table.text_columns {
                        ""
                    } else {
                        " class=\"num\""
                    };
                    let _ = write!(s, "<td{class}>{}</td>", escape(c));
                }
                s.push_str("</tr>\n");
            }
        }
    }
    s.push_str("</tbody>\n</table>\n");
    s
}

fn steps_figures(report: &EvalReport) -> String {
    let Some(sweep) = &report.steps_sweep else {
        return String::new();
    };
    let mut s = String::from("<div class=\"figures\">\n");
    for quantity in [Quantity::Position, Quantity::Orientation] {
        for metric in Metric::ALL {
            if let Some(svg) = metric_vs_steps(sweep, quantity, metric) {
                let _ = writeln!(s, "<figure>{svg}</figure>");
            }
        }
    }
    s.push_str("</div>\n");
    s
}

fn overlay_figures(report: &EvalReport) -> String {
    let mut s = String::new();
    for (i, run) in report.runs.iter().enumerate() {
        let figures: Vec<String> = run
            .sequences
            .iter()
            .filter_map(|seq| {
                let svg = trajectory_overlay(seq)?;
                Some(format!(
                    "<figure>{svg}<figcaption>{}: ATE {:.2} m, RTE {:.2} m ({} poses)</figcaption></figure>",
                    escape(&seq.name()),
                    seq.metrics_3d.position.ate,
                    seq.metrics_3d.position.rte,
                    seq.samples
                ))
            })
            .collect();
        if figures.is_empty() {
            continue;
        }
        let _ = writeln!(
            s,
            "<h2 id=\"overlays-{}\">Trajectories: {}</h2>\n<p>Ground truth (black) and estimate (red) in the horizontal plane, equal axes; the green dot marks the start. Protocol: {}; alignment: {}.</p>\n<div class=\"figures\">",
            i + 1,
            escape(&run.label),
            escape(&report.protocol),
            escape(&report.alignment)
        );
        for f in figures {
            let _ = writeln!(s, "{f}");
        }
        let _ = writeln!(s, "</div>");
    }
    s
}
