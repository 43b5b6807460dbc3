//! Writing the report (HTML, Markdown, JSON) and reading its JSON back.

use std::path::{Path, PathBuf};

use pdnav_core::io::atomic::write_files;
use pdnav_core::io::json::{parse_json as parse_json_text, read_json, to_json_text};
use pdnav_core::Result;

use crate::html::render_html;
use crate::markdown::render_markdown;
use crate::schema::EvalReport;

pub const HTML_FILE: &str = "report.html";
pub const MARKDOWN_FILE: &str = "report.md";
pub const JSON_FILE: &str = "report.json";

/// Where [`write_report`] put the three files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReportFiles {
    pub html: PathBuf,
    pub markdown: PathBuf,
    pub json: PathBuf,
}

/// The report as pretty-printed JSON. Fails on a non-finite number, which JSON cannot hold
/// (serde_json would silently write `null`).
pub fn render_json(report: &EvalReport) -> Result<String> {
    report.validate()?;
    to_json_text(report)
}

/// Parses a report written by [`render_json`]; `path` names the source in errors.
pub fn parse_json(text: &str, path: &Path) -> Result<EvalReport> {
    parse_json_text(path, text)
}

/// Reads a `report.json`.
pub fn read_report(path: &Path) -> Result<EvalReport> {
    read_json(path)
}

/// Writes `report.html`, `report.md` and `report.json` into `dir` (created if missing). All three
/// are written to temporary names in `dir` before any is renamed into place, so a reader never
/// sees a half-written report and an interrupted run leaves any previous report intact.
pub fn write_report(dir: &Path, report: &EvalReport) -> Result<ReportFiles> {
    let json = render_json(report)?;
    let files = ReportFiles {
        html: dir.join(HTML_FILE),
        markdown: dir.join(MARKDOWN_FILE),
        json: dir.join(JSON_FILE),
    };
    let markdown = render_markdown(report);
    let html = render_html(report);
    write_files(&[
        (&files.json, json.as_bytes()),
        (&files.markdown, markdown.as_bytes()),
        (&files.html, html.as_bytes()),
    ])?;
    Ok(files)
}
