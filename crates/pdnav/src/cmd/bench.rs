//! `pdnav bench`: milliseconds per window of one denoising pass (the UNet layout, the UNet
//! forward at t = 999 and the layout back; see `pdnav_model::pedestrian_diffusion::
//! time_denoising_pass` for what is and is not included), per configuration and batch size.

use pdnav_model::pedestrian_diffusion::{time_denoising_pass, PassTimings, PdConfig};
use serde_json::json;

#[derive(clap::Args)]
pub struct Args {
    /// Model configurations (paper, small, tiny), comma-separated.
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
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let configs = args
        .config
        .iter()
        .map(|name| PdConfig::by_name(name))
        .collect::<Result<Vec<_>, _>>()?;
    if !args.json {
        println!(
            "one denoising pass (UNet layout + forward at t = 999 + layout back), Flex CPU backend"
        );
        println!(
            "{:<8} {:>6} {:>14} {:>12} {:>12}   (ms per window, {} timed after {} warm-up)",
            "config", "batch", "median", "min", "max", args.iters, args.warmup
        );
    }
    let mut cases = Vec::new();
    for config in &configs {
        for &batch in &args.batch {
            let t = time_denoising_pass(config, batch, args.warmup, args.iters)?;
            if !args.json {
                print_row(&t);
            }
            cases.push(t);
        }
    }
    if args.json {
        let rows: Vec<_> = cases
            .iter()
            .map(|t| {
                json!({
                    "config": t.config,
                    "batch": t.batch,
                    "warmup": t.warmup,
                    "median_ms_per_window": t.median_ms(),
                    "min_ms_per_window": t.min_ms(),
                    "max_ms_per_window": t.max_ms(),
                    "ms_per_window": t.per_window_ms,
                })
            })
            .collect();
        let value = json!({
            "pass": "to_unet_input + Unet3d forward (t = 999, 78 context tokens) + from_unet_output, \
                     Flex CPU backend, no autodiff, output read back",
            "threads": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
            "cases": rows,
        });
        println!("{}", serde_json::to_string_pretty(&value)?);
    }
    Ok(())
}

fn print_row(t: &PassTimings) {
    println!(
        "{:<8} {:>6} {:>14.2} {:>12.2} {:>12.2}",
        t.config,
        t.batch,
        t.median_ms(),
        t.min_ms(),
        t.max_ms()
    );
}
