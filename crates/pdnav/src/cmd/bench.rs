//! `pdnav bench`: milliseconds per window of one denoising pass of a PD configuration (the UNet
//! layout, the UNet forward at t = 999 and the layout back; see `pdnav_model::
//! pedestrian_diffusion::time_denoising_pass` for what is and is not included) or of one forward
//! pass of a baseline preset (`pdnav_baselines::bench`), per configuration and batch size.

use pdnav_baselines::{bench::time_forward_pass, BaselinePreset};
use pdnav_model::pedestrian_diffusion::{time_denoising_pass, PassTimings, PdConfig};
use pdnav_train::step_bench::{time_baseline_training, time_pd_training, TrainTimings};
use serde_json::json;
use strum::VariantNames;

/// A configuration `--config` names.
enum Case {
    Pd(Box<PdConfig>),
    Baseline(BaselinePreset),
}

impl Case {
    fn by_name(name: &str) -> anyhow::Result<Case> {
        if let Ok(preset) = BaselinePreset::by_name(name) {
            return Ok(Case::Baseline(preset));
        }
        PdConfig::by_name(name)
            .map(|c| Case::Pd(Box::new(c)))
            .map_err(|e| {
                anyhow::anyhow!(
                    "{e}; or a baseline preset: {}",
                    BaselinePreset::VARIANTS.join(", ")
                )
            })
    }

    fn time(&self, batch: usize, warmup: usize, iters: usize) -> anyhow::Result<PassTimings> {
        Ok(match self {
            Case::Pd(c) => time_denoising_pass(c, batch, warmup, iters)?,
            Case::Baseline(p) => time_forward_pass(p.name(), &p.config(), batch, warmup, iters)?,
        })
    }

    fn time_training(
        &self,
        batch: usize,
        warmup: usize,
        iters: usize,
    ) -> anyhow::Result<TrainTimings> {
        Ok(match self {
            Case::Pd(c) => time_pd_training(c, batch, warmup, iters)?,
            Case::Baseline(p) => {
                time_baseline_training(p.name(), &p.config(), batch, warmup, iters)?
            }
        })
    }

    /// What one timed pass is, for the JSON.
    fn pass(&self) -> &'static str {
        match self {
            Case::Pd(_) => {
                "to_unet_input + Unet3d forward (t = 999, 78 context tokens) + from_unet_output"
            }
            Case::Baseline(_) => "the network's forward on random windows of the preset's length",
        }
    }
}

#[derive(clap::Args)]
pub struct Args {
    /// PD configurations (paper, small, tiny) or baseline presets (ronin-resnet, tlio-pd, ...),
    /// comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "paper,small")]
    pub config: Vec<String>,
    /// Batch sizes, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,32")]
    pub batch: Vec<usize>,
    /// Untimed passes before timing (the first also initialises the weights).
    #[arg(long, default_value_t = 2)]
    pub warmup: usize,
    /// Timed passes per case.
    #[arg(long, default_value_t = 10)]
    pub iters: usize,
    /// Also time training steps (loss, backward, AdamW, EMA; `pdnav_train::step_bench`) at each
    /// batch size: windows per second.
    #[arg(long)]
    pub train: bool,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let configs = args
        .config
        .iter()
        .map(|name| Case::by_name(name))
        .collect::<anyhow::Result<Vec<_>>>()?;
    if !args.json {
        println!(
            "PD: one denoising pass (UNet layout + forward at t = 999 + layout back); baselines: \
             one forward pass; Flex CPU backend"
        );
        println!(
            "{:<16} {:>6} {:>10} {:>10} {:>10} {:>12} {:>14}   (ms per window, {} timed after {} warm-up)",
            "config", "batch", "median", "min", "max", "peak MB", "train win/s", args.iters, args.warmup
        );
    }
    let mut rows = Vec::new();
    for case in &configs {
        for &batch in &args.batch {
            let t = case.time(batch, args.warmup, args.iters)?;
            let train = args
                .train
                .then(|| case.time_training(batch, args.warmup, args.iters))
                .transpose()?;
            let peak = peak_memory_mb();
            if args.json {
                let mut row = json!({
                    "config": t.config,
                    "pass": case.pass(),
                    "batch": t.batch,
                    "warmup": t.warmup,
                    "median_ms_per_window": t.median_ms(),
                    "min_ms_per_window": t.min_ms(),
                    "max_ms_per_window": t.max_ms(),
                    "ms_per_window": t.per_window_ms,
                    "process_peak_memory_mb": peak,
                });
                if let Some(train) = &train {
                    row["train_windows_per_second"] = json!(train.windows_per_second());
                    row["train_seconds_per_step"] = json!(train.seconds_per_step);
                }
                rows.push(row);
            } else {
                print_row(&t, peak, train.as_ref());
            }
        }
    }
    if args.json {
        let value = json!({
            "backend": "Flex CPU backend, f32, no autodiff, output read back; training: \
                        autodiff, AdamW, global-norm clipping, EMA 0.999, one synthetic batch",
            "threads": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
            "peak_memory": "the process's resident peak (VmHWM) after the case, cumulative over \
                            the cases before it: bench one configuration per process for its own",
            "cases": rows,
        });
        println!("{}", serde_json::to_string_pretty(&value)?);
    }
    Ok(())
}

/// The process's peak resident memory (Linux `VmHWM`), in MB; `None` elsewhere.
fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

fn print_row(t: &PassTimings, peak_mb: Option<f64>, train: Option<&TrainTimings>) {
    println!(
        "{:<16} {:>6} {:>10.2} {:>10.2} {:>10.2} {:>12} {:>14}",
        t.config,
        t.batch,
        t.median_ms(),
        t.min_ms(),
        t.max_ms(),
        peak_mb.map_or("-".to_string(), |m| format!("{m:.0}")),
        train.map_or("-".to_string(), |t| format!(
            "{:.1}",
            t.windows_per_second()
        ))
    );
}
