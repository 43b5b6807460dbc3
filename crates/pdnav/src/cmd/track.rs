//! `pdnav track --model DIR [--input LOG] [--out OUT.tum]`: a phone log (the CSV `infer` reads)
//! tracked as it is written, from standard input or a file that is still growing (followed like
//! `tail -f`). Each stretch of trajectory is written (TUM) as soon as its windows have run,
//! flushed, and equal to what `infer` writes for those samples on the finished log with the same
//! `--batch`, `--seed`, `--steps` and `--prompt` (`pdnav_eval::streaming` says what differs).
//! The output file is a log written as it goes: a previous file stays as it was until the first
//! stretch replaces it whole (written beside it and renamed), and the stretches after it are
//! appended, each in one write; one that a full disk cuts short is cut off again, so that the
//! file ends with a whole stretch. The end of the input, `--idle`
//! seconds without a new line, or Ctrl-C (status 130) run the last windows and end; a malformed
//! line ends the run with an error naming it (status 1), after the stretches already written; a
//! second Ctrl-C exits at once, which can cut the stretch being written.
//!
//! A Sensor Logger or phyphox export (folder, zip or one set's CSV), which the app writes whole
//! when the recording stops, is loaded by its loader as `infer` loads it and then run through the
//! same tracker, stretch by stretch (`pdnav_eval::streaming::track_recording`).

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, SyncSender};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use pdnav_data::Format;
use pdnav_eval::estimator::{PredictRequest, PromptChoice, DEFAULT_SEED};
use pdnav_eval::estimators::PdEstimator;
use pdnav_eval::streaming::{track_recording, PhoneTracker};
use pdnav_model::model_folder::{model_kind, resolve_model_dir, ModelKind};

use crate::cancel;

/// How often a followed file is polled for new lines, and Ctrl-C and `--idle` are checked.
const POLL: Duration = Duration::from_millis(50);
/// Lines read ahead of the tracker.
const READ_AHEAD: usize = 4096;

#[derive(clap::Args)]
pub struct Args {
    /// A PD model folder, or a training run folder (its best checkpoint).
    #[arg(long)]
    pub model: PathBuf,
    /// The phone log: a CSV whose first line names the columns (time, accelerometer, gyroscope,
    /// optionally the orientation quaternion), followed as it grows; `-`: standard input. A
    /// Sensor Logger or phyphox export is read whole, then tracked.
    #[arg(long, default_value = "-")]
    pub input: PathBuf,
    /// Stop at the end of the file instead of waiting for more lines (standard input always
    /// ends at its end).
    #[arg(long)]
    pub stop_at_eof: bool,
    /// End after this many seconds without a new line.
    #[arg(long, value_name = "SECONDS")]
    pub idle: Option<f64>,
    /// Output trajectory (TUM), replaced when the first stretch is ready (or at the end of a run
    /// that gave none), then appended to stretch by stretch (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// DPM-Solver++ steps (default: the model's, 1).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Prompt sentence; `unknown` for the unknown-profile condition (default: a phone log's
    /// profile).
    #[arg(long)]
    pub prompt: Option<String>,
    /// Seed of the sampling noise.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Windows (1 s each) per forward pass: a stretch is written every BATCH windows, the same
    /// trajectory as `infer --batch BATCH` (whose default is 32).
    #[arg(long, default_value_t = 1,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    pub batch: usize,
}

/// Ctrl-C ended the run after the trajectory of everything read was written.
#[derive(Debug, thiserror::Error)]
#[error("interrupted: the trajectory of every line read is written")]
pub struct Stopped;

pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(idle) = args.idle {
        if !(idle.is_finite() && idle > 0.0) {
            bail!("--idle must be a positive number of seconds, got {idle}");
        }
    }
    let stdin = args.input.as_os_str() == "-";
    if let (Some(out), false) = (&args.out, stdin) {
        if same_file(out, &args.input) {
            bail!(
                "the trajectory file {} is the input log: choose another output path",
                out.display()
            );
        }
    }
    let dir = resolve_model_dir(&args.model)
        .with_context(|| format!("loading the model {}", args.model.display()))?;
    if model_kind(&dir)? != ModelKind::Pd {
        bail!(
            "{}: track streams PD models (their 1 s windows are independent); infer runs the \
             other kinds",
            dir.display()
        );
    }
    let estimator =
        PdEstimator::load(&dir).with_context(|| format!("loading the model {}", dir.display()))?;
    if !stdin && is_app_export(&args.input) {
        return track_export(&args, &estimator);
    }
    let request = request(&args);
    let source = if stdin {
        PathBuf::from("<stdin>")
    } else {
        args.input.clone()
    };
    let lines = read_lines(
        (!stdin).then_some(args.input.as_path()),
        !stdin && !args.stop_at_eof,
    )?;
    let mut out = sink(&args);
    let mut tracker = PhoneTracker::new(&estimator, request, &source);
    let _ = cancel::flag();

    let mut writer = Stretches::default();
    let mut line = 0;
    let mut last_line = Instant::now();
    let stopped = loop {
        if cancel::requested() {
            break true;
        }
        match lines.recv_timeout(POLL) {
            Ok(Ok(bytes)) => {
                line += 1;
                last_line = Instant::now();
                let text = std::str::from_utf8(&bytes)
                    .map_err(|_| anyhow::anyhow!("{}:{line}: not UTF-8 text", source.display()))?;
                let started = Instant::now();
                let stretches = tracker.push_line(line, text.trim_end_matches(['\n', '\r']))?;
                writer.compute += started.elapsed();
                writer.write(&mut out, &stretches, tracker.latest_time())?;
            }
            Ok(Err(e)) => return Err(e).with_context(|| format!("reading {}", source.display())),
            Err(RecvTimeoutError::Disconnected) => break false,
            Err(RecvTimeoutError::Timeout) => match args.idle {
                Some(idle) if last_line.elapsed().as_secs_f64() >= idle => {
                    eprintln!("no new line for {idle} s: ending");
                    break false;
                }
                _ => {}
            },
        }
    };
    let started = Instant::now();
    let stretches = tracker.finish()?;
    writer.compute += started.elapsed();
    writer.write(&mut out, &stretches, tracker.latest_time())?;
    out.finish()?;

    let stats = tracker.stats();
    let seconds = stats.samples as f64 / pdnav_data::RECORDING_RATE_HZ;
    let compute = writer.compute.as_secs_f64();
    eprintln!(
        "processed {seconds:.1} s of IMU ({} samples, {} windows in {} batches of up to {}{}) \
         in {compute:.2} s: {:.1}x real time; {} rows dropped for a missing value",
        stats.samples,
        stats.windows,
        stats.batches,
        args.batch,
        stats
            .steps
            .map_or(String::new(), |t| format!(", {t} step(s)")),
        seconds / compute.max(1e-9),
        tracker.resampler().dropped_rows()
    );
    eprintln!(
        "latency: a stretch came {:.2} s (mean) to {:.2} s (max) of IMU after its first sample \
         ({} window(s) and the resampling and attitude lookahead), plus {:.0} ms (mean) to {:.0} \
         ms (max) in the model per batch",
        writer.mean_latency(),
        writer.max_latency,
        args.batch,
        stats.compute.as_secs_f64() * 1e3 / stats.batches.max(1) as f64,
        stats.slowest_batch.as_secs_f64() * 1e3
    );
    if let Some(prompt) = &stats.prompt {
        eprintln!("prompt: {prompt}");
    }
    for note in tracker.notes() {
        eprintln!("note: {note}");
    }
    if stopped {
        return Err(Stopped.into());
    }
    Ok(())
}

/// The prediction settings of the command line.
fn request(args: &Args) -> PredictRequest {
    PredictRequest {
        steps: args.steps,
        prompt: PromptChoice::from_arg(args.prompt.as_deref()),
        seed: args.seed,
        batch: args.batch,
    }
}

/// Where the stretches go: `--out`, else standard output.
fn sink(args: &Args) -> Sink {
    match &args.out {
        Some(path) => Sink::File {
            path: path.clone(),
            file: None,
            whole: 0,
        },
        None => Sink::Stdout(std::io::stdout().lock()),
    }
}

/// Whether `path` is a Sensor Logger or phyphox export (a folder, a zip, or one set's CSV),
/// which the app writes whole when the recording stops.
fn is_app_export(path: &Path) -> bool {
    matches!(
        pdnav_data::detect(path),
        Ok(Format::SensorLogger | Format::Phyphox)
    )
}

/// `track` on an app export: loaded whole by its loader (as `infer` loads it), then run
/// through the tracker batch by batch, each stretch written as it completes.
fn track_export(args: &Args, estimator: &PdEstimator) -> anyhow::Result<()> {
    let recording = pdnav_eval::inference::load_recording(&args.input, None, None)
        .with_context(|| format!("loading {}", args.input.display()))?;
    for note in &recording.provenance.notes {
        eprintln!("note: {note}");
    }
    let request = request(args);
    let mut out = sink(args);
    let mut writer = Stretches::default();
    let latest = recording.t.last().copied();
    let stats = track_recording(estimator, request, &recording, |stretch| {
        writer
            .write(&mut out, &[stretch], latest)
            .map_err(|e| pdnav_eval::Error::invalid(format!("{e:#}")))
    })?;
    out.finish()?;
    eprintln!(
        "processed {:.1} s of IMU ({} samples, {} windows in {} batches of up to {}) in {:.2} \
         s of model time",
        recording.duration_s(),
        stats.samples,
        stats.windows,
        stats.batches,
        args.batch,
        stats.compute.as_secs_f64()
    );
    Ok(())
}

/// Writes stretches as TUM (the header once) and keeps the timings.
#[derive(Default)]
struct Stretches {
    written: usize,
    compute: Duration,
    latency_sum: f64,
    max_latency: f64,
}

impl Stretches {
    /// Writes `stretches` and flushes; `latest` is the time of the last row read, from which
    /// each stretch's latency (since its first sample) is measured.
    fn write(
        &mut self,
        out: &mut Sink,
        stretches: &[pdnav_core::trajectory::Trajectory],
        latest: Option<f64>,
    ) -> anyhow::Result<()> {
        for stretch in stretches {
            let text = pdnav_core::io::tum::tum_text(stretch)?;
            let text = if self.written == 0 {
                text.as_str()
            } else {
                text.split_once('\n').map_or("", |(_, poses)| poses)
            };
            out.write(text.as_bytes())?;
            if let (Some(latest), Some(first)) = (latest, stretch.t.first()) {
                let latency = (latest - first).max(0.0);
                self.latency_sum += latency;
                self.max_latency = self.max_latency.max(latency);
            }
            self.written += 1;
        }
        Ok(())
    }

    fn mean_latency(&self) -> f64 {
        self.latency_sum / self.written.max(1) as f64
    }
}

/// Where the stretches go: standard output, or the `--out` file, created by the first stretch
/// (through a temporary file beside it, so that a previous file stays whole until then) and
/// appended to after it; `whole` counts the bytes of the stretches written whole.
enum Sink {
    Stdout(std::io::StdoutLock<'static>),
    File {
        path: PathBuf,
        file: Option<File>,
        whole: u64,
    },
}

impl Sink {
    /// Writes one stretch's text and flushes it. A file that the write leaves cut short (a
    /// full disk, a file-size limit) is cut back to its last whole stretch.
    fn write(&mut self, text: &[u8]) -> anyhow::Result<()> {
        match self {
            Sink::Stdout(out) => out
                .write_all(text)
                .and_then(|()| out.flush())
                .context("writing the trajectory to standard output"),
            Sink::File { path, file, whole } => {
                let Some(f) = file else {
                    pdnav_core::io::atomic::write_file(path, text)
                        .context("writing the trajectory")?;
                    let opened = OpenOptions::new()
                        .append(true)
                        .open(&*path)
                        .with_context(|| format!("opening {} to append to it", path.display()))?;
                    *file = Some(opened);
                    *whole = text.len() as u64;
                    return Ok(());
                };
                if let Err(e) = f.write_all(text) {
                    let cut = f.set_len(*whole).is_ok();
                    return Err(e).with_context(|| {
                        format!(
                            "writing the trajectory to {}{}",
                            path.display(),
                            if cut {
                                " (it ends with the last stretch written whole)"
                            } else {
                                ""
                            }
                        )
                    });
                }
                *whole += text.len() as u64;
                Ok(())
            }
        }
    }

    /// Ends the output: a file that no stretch created is replaced by an empty one, so that it
    /// never shows an earlier run's trajectory as this one's.
    fn finish(&mut self) -> anyhow::Result<()> {
        if let Sink::File {
            path, file: None, ..
        } = self
        {
            pdnav_core::io::atomic::write_file(path, b"").context("writing the trajectory")?;
        }
        Ok(())
    }
}

/// A line of input (with its end), or the error that ended the reading.
type Line = std::io::Result<Vec<u8>>;

/// Lines of `path` (standard input for `None`) read on their own thread, so that waiting for
/// input never blocks Ctrl-C or `--idle`; with `follow`, the end of the file is waited at (a
/// line is passed on once its newline has arrived). The channel closes at the end.
fn read_lines(path: Option<&Path>, follow: bool) -> anyhow::Result<Receiver<Line>> {
    let reader: Box<dyn BufRead + Send> = match path {
        Some(p) => Box::new(BufReader::new(
            File::open(p).with_context(|| format!("opening {}", p.display()))?,
        )),
        None => Box::new(BufReader::new(std::io::stdin())),
    };
    let (tx, rx) = mpsc::sync_channel(READ_AHEAD);
    std::thread::spawn(move || pass_lines(reader, follow, &tx));
    Ok(rx)
}

fn pass_lines(mut reader: Box<dyn BufRead + Send>, follow: bool, tx: &SyncSender<Line>) {
    let mut line = Vec::new();
    loop {
        match reader.read_until(b'\n', &mut line) {
            Ok(0) if follow => std::thread::sleep(POLL),
            Ok(0) => {
                if !line.is_empty() {
                    let _ = tx.send(Ok(line));
                }
                return;
            }
            Ok(_) if line.ends_with(b"\n") => {
                if tx.send(Ok(std::mem::take(&mut line))).is_err() {
                    return;
                }
            }
            // A line still being written: wait for its end.
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => {
                let _ = tx.send(Err(e));
                return;
            }
        }
    }
}

/// Whether `a` and `b` name the same file.
fn same_file(a: &Path, b: &Path) -> bool {
    a == b
        || matches!(
            (std::fs::canonicalize(a), std::fs::canonicalize(b)),
            (Ok(a), Ok(b)) if a == b
        )
}
