//! Markdown, HTML and JSON rendering of a hand-made report: the numbers appear formatted as in
//! the paper, every metric table names protocol and alignment, the HTML is self-contained and
//! well formed, and the JSON round-trips.

use std::path::Path;

use crate::support::sample_report;
use pdnav_report::{
    parse_json, read_report, render_html, render_json, render_markdown, tables, write_report, Row,
    HTML_FILE, JSON_FILE, MARKDOWN_FILE,
};

#[test]
fn markdown_has_the_paper_tables_with_hand_computed_numbers() {
    let md = render_markdown(&sample_report());
    // 3D table of the main run: orientation section, then position; A = 1, 2, 3 m, B = 4, 6 m.
    for line in [
        "## 3D performance: PD (diffusion), T = 1, known prompts",
        "| Dataset | Seq | ATE | RTE | TLR | MCS |",
        "|:--|--:|--:|--:|--:|--:|",
        "| **Orientation (rad)** |  |  |  |  |  |",
        "| A | 3 | 0.20 ± 0.10 | 0.10 ± 0.05 | 0.99 ± 0.00 | 0.90 ± 0.00 |",
        "| **Position (m)** |  |  |  |  |  |",
        "| A | 3 | 2.00 ± 1.00 | 1.00 ± 0.50 | 0.98 ± 0.00 | 0.80 ± 0.00 |",
        "| B | 2 | 5.00 ± 1.41 | 2.50 ± 0.71 | 0.98 ± 0.00 | 0.80 ± 0.00 |",
        "| Total | 5 | 3.20 ± 1.92 | 1.60 ± 0.96 | 0.98 ± 0.00 | 0.80 ± 0.00 |",
        // Regression ablation (×1.5, no steps).
        "## 3D performance: PD regression &lt;ablation&gt;, known prompts",
        "| A | 3 | 3.00 ± 1.50 | 1.50 ± 0.75 | 0.98 ± 0.00 | 0.80 ± 0.00 |",
        // 2D table: position 0.9 × ATE, 0.4 × ATE; yaw ATE / 11, ATE / 22.
        "| Method | Dataset | Seq | Pos. ATE (m) | Pos. RTE (m) | Yaw ATE (rad) | Yaw RTE (rad) |",
        "| PD (diffusion) | A | 3 | 1.80 ± 0.90 | 0.80 ± 0.40 | 0.18 ± 0.09 | 0.09 ± 0.05 |",
        // Computation: 107.71 ms per 100-frame window = 1.077 ms per frame.
        "| PD | NVIDIA H100 (fp32) | 37.26 | 5.83 | 100 | 444.09 | 107.71 | 1.077 | 12.50 | 0.125 |",
        "| Parameters: total | 37259788 (37.26 M) |",
    ] {
        assert!(md.lines().any(|l| l == line), "missing line {line:?} in\n{md}");
    }
    // Steps sweep, T sorted, A at T = 1 has ATE × 1.1; prompt ablation unknown before known.
    let steps = section(&md, "## Inference steps sweep");
    let t: Vec<&str> = steps
        .lines()
        .filter_map(|l| l.split(" | ").next())
        .filter(|c| c.starts_with("| T ="))
        .collect();
    assert_eq!(&t[..3], ["| T = 1", "| T = 2", "| T = 5"]);
    let t1 = steps.lines().find(|l| l.starts_with("| T = 1 |")).unwrap();
    assert!(
        t1.starts_with("| T = 1 | 0.22 ± 0.11 |") && t1.contains("| 2.20 ± 1.10 |"),
        "{t1}"
    );
    let prompts = section(&md, "## Prompt ablation");
    let a = prompts.find("| **A** |").unwrap();
    let (unknown, known) = (
        prompts.find("| unknown | 0.25 ± ").unwrap(),
        prompts.find("| known | 0.20 ± 0.10").unwrap(),
    );
    assert!(a < unknown && unknown < known, "{prompts}");
}

/// The text from `heading` to the next level-2 heading.
fn section<'a>(md: &'a str, heading: &str) -> &'a str {
    let start = md.find(heading).unwrap_or_else(|| panic!("no {heading}"));
    let rest = &md[start + 3..];
    &md[start..start + 3 + rest.find("\n## ").unwrap_or(rest.len())]
}

#[test]
fn every_metric_table_states_protocol_alignment_and_aggregation() {
    let report = sample_report();
    let all = tables(&report);
    let metric_tables: Vec<_> = all
        .iter()
        .filter(|t| !matches!(t.id.as_str(), "model" | "computation"))
        .collect();
    assert_eq!(
        metric_tables.len(),
        2 + 1 + 1 + 1 + 2,
        "{:?}",
        all.iter().map(|t| &t.id).collect::<Vec<_>>()
    );
    for t in metric_tables {
        for needle in [
            "Protocol: euclidean",
            "alignment: se3",
            "orientation: integrated predicted ω",
        ] {
            assert!(
                t.caption.contains(needle),
                "table {} caption lacks {needle:?}: {}",
                t.id,
                t.caption
            );
        }
        if !t.id.starts_with("sequences") {
            assert!(t.caption.contains("sample std (n − 1)"), "{}", t.caption);
        }
        for row in &t.rows {
            if let Row::Cells(c) = row {
                assert_eq!(c.len(), t.header.len(), "table {}", t.id);
            }
        }
    }
}

#[test]
fn html_is_self_contained_and_well_formed() {
    let html = render_html(&sample_report());
    for banned in [
        "http://", "https://", "url(", "@import", "<script", "src=", "<link", "//cdn",
    ] {
        assert!(!html.contains(banned), "HTML contains {banned:?}");
    }
    for (i, _) in html.match_indices("href=\"") {
        assert_eq!(
            &html[i + 6..i + 7],
            "#",
            "non-local link at {}",
            &html[i..i + 40]
        );
    }
    // Text is escaped, numbers are there.
    assert!(html.contains("<title>pdnav evaluation &amp; test</title>"));
    assert!(html.contains("PD regression &lt;ablation&gt;"));
    assert!(html.contains("<td class=\"num\">3.20 ± 1.92</td>"));
    assert!(html.contains("<td class=\"num\">1.077</td>"));
    // 2 runs × 5 overlays, 8 steps plots, 1 embedding.
    assert_eq!(html.matches("<svg").count(), 10 + 8 + 1);
    assert_balanced(&html);
    assert_svg_numbers_finite(&html);
}

const VOID: [&str; 4] = ["meta", "br", "hr", "img"];

fn tags(html: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find('<') {
        rest = &rest[i + 1..];
        let end = rest.find('>').expect("unterminated tag");
        out.push(&rest[..end]);
        rest = &rest[end + 1..];
    }
    out
}

fn assert_balanced(html: &str) {
    let mut stack: Vec<&str> = Vec::new();
    for tag in tags(html) {
        if tag.starts_with('!') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(stack.pop(), Some(name.trim()), "unbalanced </{name}>");
            continue;
        }
        let name = tag.split_whitespace().next().unwrap();
        if tag.ends_with('/') || VOID.contains(&name) {
            continue;
        }
        stack.push(name);
    }
    assert!(stack.is_empty(), "unclosed: {stack:?}");
}

fn attributes(tag: &str) -> Vec<(&str, &str)> {
    let mut out = Vec::new();
    let mut rest = tag;
    while let Some(eq) = rest.find("=\"") {
        let key = rest[..eq].rsplit(char::is_whitespace).next().unwrap();
        let after = &rest[eq + 2..];
        let close = after.find('"').unwrap();
        out.push((key, &after[..close]));
        rest = &after[close + 1..];
    }
    out
}

fn assert_svg_numbers_finite(html: &str) {
    let mut checked = 0;
    for tag in tags(html) {
        let name = tag.split_whitespace().next().unwrap_or("");
        if !["svg", "line", "polyline", "circle", "rect", "text"].contains(&name) {
            continue;
        }
        for (key, value) in attributes(tag) {
            let numbers: Vec<&str> = match key {
                "x" | "y" | "x1" | "y1" | "x2" | "y2" | "cx" | "cy" | "r" | "width" | "height" => {
                    vec![value]
                }
                "points" | "viewBox" => value.split([' ', ',']).collect(),
                "transform" => value
                    .trim_start_matches("rotate(")
                    .trim_end_matches(')')
                    .split(' ')
                    .collect(),
                _ => continue,
            };
            for n in numbers {
                let v: f64 = n
                    .parse()
                    .unwrap_or_else(|_| panic!("{key}={n:?} is not a number in <{tag}>"));
                assert!(v.is_finite(), "{key}={n} in <{name}>");
                checked += 1;
            }
        }
    }
    assert!(checked > 1000, "only {checked} numbers checked");
}

#[test]
fn json_round_trips_exactly() {
    let report = sample_report();
    let json = render_json(&report).unwrap();
    assert_eq!(parse_json(&json, Path::new("report.json")).unwrap(), report);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(
        v["runs"][0]["per_dataset"][0]["summary_3d"]["position"]["ate"]["mean"],
        2.0
    );
    assert_eq!(v["runs"][0]["prompt"], "known");
    assert_eq!(v["aggregation"]["std"], "sample");
    assert_eq!(v["embeddings"][0]["method"]["kind"], "tsne");
}

#[test]
fn non_finite_values_are_refused_not_written_as_null() {
    let mut report = sample_report();
    report.runs[0].sequences[0].metrics_3d.position.ate = f64::NAN;
    let err = render_json(&report).unwrap_err().to_string();
    assert!(err.contains("A/a1") && err.contains("ATE"), "{err}");
    let dir = tempfile::tempdir().unwrap();
    assert!(write_report(&dir.path().join("out"), &report).is_err());
    assert!(!dir.path().join("out").exists());
    let mut report = sample_report();
    report.embeddings[0].points[1][0] = f64::INFINITY;
    assert!(render_json(&report)
        .unwrap_err()
        .to_string()
        .contains("spectra by profile"));
}

#[test]
fn bad_json_names_file_and_line() {
    let err = parse_json("{\n  \"title\": 5\n}", Path::new("dir/report.json"))
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("dir/report.json:2:"), "{err}");
}

#[test]
fn write_report_writes_three_files_atomically() {
    // Under cargo's per-target scratch folder, so that the sample report can be looked at.
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report_render");
    if out.exists() {
        std::fs::remove_dir_all(&out).unwrap();
    }
    let report = sample_report();
    let files = write_report(&out, &report).unwrap();
    assert_eq!(files.html, out.join(HTML_FILE));
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [HTML_FILE, JSON_FILE, MARKDOWN_FILE],
        "temporary files left behind?"
    );
    assert_eq!(read_report(&files.json).unwrap(), report);
    assert_eq!(
        std::fs::read_to_string(&files.markdown).unwrap(),
        render_markdown(&report)
    );
    assert_eq!(
        std::fs::read_to_string(&files.html).unwrap(),
        render_html(&report)
    );
    // Rewriting replaces the files in place.
    write_report(&out, &report).unwrap();
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 3);
}

#[test]
fn position_only_runs_have_no_orientation_rows() {
    let mut report = sample_report();
    let mut seqs = crate::support::sequences(1.0);
    for s in &mut seqs {
        s.metrics_3d.orientation = None;
        s.metrics_2d = None;
    }
    report.runs = vec![pdnav_report::ModelRun::new(
        "PD",
        Some(1),
        pdnav_report::Prompt::Known,
        seqs,
        &report.aggregation,
    )
    .unwrap()];
    let t = &tables(&report)[1];
    assert_eq!(t.rows[0], Row::Section("Position (m)".into()));
    assert_eq!(t.rows.len(), 1 + 3);
    assert!(tables(&report).iter().all(|t| t.id != "performance-2d"));
}
