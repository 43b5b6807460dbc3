//! Writing the report (HTML, Markdown, JSON) and reading its JSON back.

use std::fs;
use std::path::{Path, PathBuf};

use crate::atomic::write_file;
use crate::{Error, Result};

use super::html::render_html;
use super::markdown::render_markdown;
use super::model::EvalReport;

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
    serde_json::to_string_pretty(report)
        .map_err(|e| Error::invalid(format!("cannot serialise the report: {e}")))
}

/// Parses a report written by [`render_json`]; `path` names the source in errors.
pub fn parse_json(text: &str, path: &Path) -> Result<EvalReport> {
    serde_json::from_str(text).map_err(|e| {
        Error::Core(pdnav_core::Error::Parse {
            path: path.to_path_buf(),
            line: e.line(),
            msg: e.to_string(),
        })
    })
}

/// Reads a `report.json`.
pub fn read_report(path: &Path) -> Result<EvalReport> {
    let text = fs::read_to_string(path).map_err(Error::io(path))?;
    parse_json(&text, path)
}

/// Writes `report.html`, `report.md` and `report.json` into `dir` (created if missing). Each file
/// is written to a temporary name in `dir` and renamed into place, so a reader never sees a
/// half-written report and an interrupted run leaves any previous report intact.
pub fn write_report(dir: &Path, report: &EvalReport) -> Result<ReportFiles> {
    let json = render_json(report)?;
    fs::create_dir_all(dir).map_err(Error::io(dir))?;
    let files = ReportFiles {
        html: dir.join(HTML_FILE),
        markdown: dir.join(MARKDOWN_FILE),
        json: dir.join(JSON_FILE),
    };
    write_file(&files.json, json.as_bytes())?;
    write_file(&files.markdown, render_markdown(report).as_bytes())?;
    write_file(&files.html, render_html(report).as_bytes())?;
    Ok(files)
}
