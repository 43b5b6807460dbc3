//! `metrics.jsonl` in the run folder: one JSON object a line, for training steps and validations.
//! A resumed run drops the lines written after its checkpoint's step, so that the file tells one
//! consistent history.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// The file name in a run folder.
pub const METRICS_FILE: &str = "metrics.jsonl";

/// One line of the log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricsRecord {
    /// `train` or `val`.
    pub kind: String,
    /// Optimiser steps completed.
    pub step: usize,
    pub epoch: usize,
    pub lr: f64,
    /// Training loss, or the validation metric.
    pub value: f64,
    /// Named parts (loss terms, validation components).
    #[serde(default)]
    pub parts: Vec<(String, f64)>,
    /// Seconds since the run (or its resume) started.
    pub elapsed_s: f64,
}

/// Appends records to `metrics.jsonl`.
#[derive(Debug)]
pub struct MetricsLog {
    path: PathBuf,
    file: File,
}

impl MetricsLog {
    /// Opens the log of `run_dir`, keeping only the records up to step `keep_through` (all
    /// earlier records of a fresh run are removed by passing 0).
    pub fn open(run_dir: &Path, keep_through: usize) -> Result<MetricsLog> {
        let path = run_dir.join(METRICS_FILE);
        let kept: Vec<String> = if path.is_file() {
            let file = File::open(&path).map_err(Error::io(&path))?;
            BufReader::new(file)
                .lines()
                .map_while(|l| l.ok())
                .filter(|l| {
                    serde_json::from_str::<MetricsRecord>(l)
                        .is_ok_and(|r| r.step <= keep_through && keep_through > 0)
                })
                .collect()
        } else {
            Vec::new()
        };
        let mut text = kept.join("\n");
        if !text.is_empty() {
            text.push('\n');
        }
        pdnav_core::io::atomic::write_file(&path, text.as_bytes())?;
        let file = OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(Error::io(&path))?;
        Ok(MetricsLog { path, file })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn write(&mut self, record: &MetricsRecord) -> Result<()> {
        let mut line = serde_json::to_string(record)
            .map_err(|e| Error::invalid(format!("cannot serialise a metrics record: {e}")))?;
        line.push('\n');
        // One write of the whole line, so that a run killed between two writes leaves no line
        // without its end (a line cut anyway, by a full disk, is dropped by the next `open`).
        self.file
            .write_all(line.as_bytes())
            .map_err(Error::io(&self.path))
    }

    /// Every record of a run folder's log.
    pub fn read(run_dir: &Path) -> Result<Vec<MetricsRecord>> {
        let path = run_dir.join(METRICS_FILE);
        let file = File::open(&path).map_err(Error::io(&path))?;
        BufReader::new(file)
            .lines()
            .enumerate()
            .map(|(i, line)| {
                let line = line.map_err(Error::io(&path))?;
                serde_json::from_str(&line)
                    .map_err(|e| Error::Data(pdnav_data::Error::parse(&path, i + 1, e.to_string())))
            })
            .collect()
    }
}
