//! Training runs side by side, each in a child `pdnav train pd` process.
//!
//! One training loop of a small model keeps about one core busy (measured on the 2-core
//! reference machine: 1.08 s per `small` step alone, 1.13 s each with two loops at once), so two
//! runs in two processes finish in the time of one. Processes rather than threads keep every
//! run deterministic: each has its own device RNG. Each child writes its output to
//! `RUN/train.log`; the parent shows one progress bar from the children's `metrics.jsonl`.

use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

use anyhow::{anyhow, Context, Result};
use pdnav_train::config::RunConfig;

/// How often the parent reads the children's progress.
const POLL: Duration = Duration::from_millis(500);
/// Bytes read from the end of a metrics log to find its last step.
const TAIL_BYTES: u64 = 16 * 1024;
/// Lines of a failed child's log quoted in the error.
const LOG_LINES_IN_ERROR: usize = 15;
/// Each child's compute threads: one core per run.
const THREADS_PER_RUN: &str = "1";

/// One training run to start.
#[derive(Debug, Clone)]
pub struct SideRun {
    pub name: String,
    pub config: RunConfig,
    pub dir: PathBuf,
    /// Continue from the run's last checkpoint.
    pub resume: bool,
    /// Optimiser steps of the run (for the progress bar).
    pub steps: usize,
}

/// Trains every run at once with `executable` (`pdnav`) and waits for all of them; an error names
/// the run that failed and quotes the end of its log.
pub fn train_side_by_side(executable: &Path, runs: &[SideRun], progress: bool) -> Result<()> {
    crate::cancel::flag();
    let mut children = Vec::with_capacity(runs.len());
    for run in runs {
        children.push((run, spawn(executable, run)?));
    }
    let total: usize = runs.iter().map(|r| r.steps).sum();
    let bar = if progress {
        let bar = ProgressBar::new(total as u64);
        bar.set_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} steps, ETA {eta} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar
    } else {
        ProgressBar::hidden()
    };
    let mut status = vec![None; children.len()];
    while status.iter().any(Option::is_none) {
        std::thread::sleep(POLL);
        let mut done = 0;
        let mut parts = Vec::new();
        for (i, (run, child)) in children.iter_mut().enumerate() {
            if status[i].is_none() {
                status[i] = child
                    .try_wait()
                    .with_context(|| run.dir.display().to_string())?;
            }
            let step =
                last_step(&run.dir.join(pdnav_train::metrics_log::METRICS_FILE)).min(run.steps);
            done += step;
            parts.push(format!("{} {step}/{}", run.name, run.steps));
        }
        bar.set_position(done as u64);
        bar.set_message(parts.join(", "));
    }
    bar.finish_and_clear();
    for ((run, _), status) in children.iter().zip(status) {
        let status = status.expect("every child has exited");
        if !status.success() && !crate::cancel::requested() {
            let log = log_path(&run.dir);
            return Err(anyhow!(
                "{} training failed ({status}); the end of {}:\n{}",
                run.name,
                log.display(),
                log_tail(&log)
            ));
        }
    }
    Ok(())
}

fn log_path(dir: &Path) -> PathBuf {
    dir.join("train.log")
}

fn spawn(executable: &Path, run: &SideRun) -> Result<Child> {
    std::fs::create_dir_all(&run.dir).with_context(|| run.dir.display().to_string())?;
    let config_path = run.dir.join("side-by-side.toml");
    let text = toml::to_string_pretty(&run.config)
        .with_context(|| format!("cannot write {}", config_path.display()))?;
    pdnav_core::io::atomic::write_file(&config_path, text.as_bytes())?;
    let log = log_path(&run.dir);
    let file = std::fs::File::create(&log).with_context(|| log.display().to_string())?;
    let err = file
        .try_clone()
        .with_context(|| log.display().to_string())?;
    let mut command = Command::new(executable);
    command
        .args(["train", "pd", "--quiet", "--config"])
        .arg(&config_path)
        .arg("--run")
        .arg(&run.dir)
        .env("RAYON_NUM_THREADS", THREADS_PER_RUN)
        .stdin(Stdio::null())
        .stdout(file)
        .stderr(err);
    if run.resume {
        command.arg("--resume");
    }
    command.spawn().map_err(|e| {
        anyhow!(
            "cannot start {} for the {} training: {e}",
            executable.display(),
            run.name
        )
    })
}

/// The step of the last line of a metrics log (0 while there is none).
fn last_step(path: &Path) -> usize {
    let Ok(mut file) = std::fs::File::open(path) else {
        return 0;
    };
    let len = file.metadata().map(|m| m.len()).unwrap_or(0);
    if file
        .seek(SeekFrom::Start(len.saturating_sub(TAIL_BYTES)))
        .is_err()
    {
        return 0;
    }
    let mut tail = String::new();
    if file.read_to_string(&mut tail).is_err() {
        return 0;
    }
    tail.lines()
        .rev()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .find_map(|v| v.get("step").and_then(serde_json::Value::as_u64))
        .map_or(0, |s| s as usize)
}

fn log_tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(LOG_LINES_IN_ERROR)..].join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn last_step_reads_the_final_complete_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("metrics.jsonl");
        assert_eq!(last_step(&path), 0);
        let mut text = String::new();
        for step in 1..=500 {
            text.push_str(&format!(
                "{{\"kind\":\"train\",\"step\":{step},\"padding\":\"{}\"}}\n",
                "x".repeat(100)
            ));
        }
        // A line being written when the parent reads is skipped.
        text.push_str("{\"kind\":\"train\",\"st");
        std::fs::write(&path, text).unwrap();
        assert_eq!(last_step(&path), 500);
    }
}
