//! The report's tables as GitHub-flavoured Markdown.

use std::fmt::Write;

use crate::schema::EvalReport;
use crate::tables::{tables, Row, Table};

/// The whole report as Markdown: header, protocol, every table, notes (plots are in the HTML).
pub fn render_markdown(report: &EvalReport) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {}\n", cell(&report.title));
    let _ = writeln!(s, "- Created: {}", cell(&report.created));
    let _ = writeln!(s, "- Model: {}", cell(&report.model.name));
    let protocol = if report.protocol_source.is_empty() {
        report.protocol.clone()
    } else {
        format!("{} ({})", report.protocol, report.protocol_source)
    };
    let _ = writeln!(s, "- Protocol: {}", cell(&protocol));
    let _ = writeln!(s, "- Alignment: {}", cell(&report.alignment));
    let _ = writeln!(s, "- Orientation: {}", cell(&report.orientation_source));
    let _ = writeln!(s, "- Aggregation: {}\n", report.aggregation.describe());
    for table in tables(report) {
        s.push_str(&render_table(&table));
    }
    if !report.embeddings.is_empty() {
        let _ = writeln!(s, "## Embeddings\n");
        for e in &report.embeddings {
            let _ = writeln!(
                s,
                "- {}: {} points, {} labels; {}",
                cell(&e.title),
                e.points.len(),
                e.classes().len(),
                e.method.describe()
            );
        }
        s.push('\n');
    }
    if !report.notes.is_empty() {
        let _ = writeln!(s, "## Notes\n");
        for n in &report.notes {
            let _ = writeln!(s, "- {}", cell(n));
        }
    }
    s
}

/// One table: a heading, its caption, then the pipe table; section rows become bold rows.
pub fn render_table(table: &Table) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## {}\n", cell(&table.title));
    let _ = writeln!(s, "{}\n", cell(&table.caption));
    let row = |cells: &[String]| {
        let cells: Vec<String> = cells.iter().map(|c| cell(c)).collect();
        format!("| {} |\n", cells.join(" | "))
    };
    s.push_str(&row(&table.header));
    let rule: Vec<String> = (0..table.header.len())
        .map(|i| if i < table.text_columns { ":--" } else { "--:" }.to_string())
        .collect();
    s.push_str(&format!("|{}|\n", rule.join("|")));
    for r in &table.rows {
        match r {
            Row::Section(title) => {
                let mut cells = vec![format!("**{}**", cell(title))];
                cells.resize(table.header.len(), String::new());
                s.push_str(&format!("| {} |\n", cells.join(" | ")));
            }
            Row::Cells(cells) => s.push_str(&row(cells)),
        }
    }
    s.push('\n');
    s
}

/// Text safe inside a table cell: pipes escaped, angle brackets as entities (so that a label is
/// never taken for an HTML tag), line breaks flattened.
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace(['\n', '\r'], " ")
}
