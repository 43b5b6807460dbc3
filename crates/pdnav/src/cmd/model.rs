//! `pdnav model summary`: parameters per part and FLOPs per window of a model configuration (a
//! PD preset or a baseline preset), counted from the configuration alone (no weights are read or
//! initialised).

use std::path::PathBuf;

use clap::ValueEnum;
use pdnav_baselines::{BaselineConfig, BaselinePreset};
use pdnav_model::pedestrian_diffusion::{Objective, ParameterCounts, PdConfig, WindowFlops};
use pdnav_model::text::TextEncoderConfig;
use serde_json::json;

/// Bytes of one f32 weight.
const F32_BYTES: usize = 4;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub command: ModelCommand,
}

#[derive(clap::Subcommand)]
pub enum ModelCommand {
    /// Parameters per part (UNet, VAE encoder, text encoder, loss weights) and FLOPs per window.
    Summary(SummaryArgs),
}

#[derive(clap::Args)]
pub struct SummaryArgs {
    /// Model configuration: paper, small or tiny (each also with the suffix -regression), or a
    /// baseline preset (ionet, ionet-pd, ronin-resnet, ronin-resnet-pd, ronin-lstm,
    /// ronin-lstm-pd, ronin-tcn, ronin-tcn-pd, tlio, tlio-pd, llio).
    #[arg(long, default_value = "paper")]
    pub config: String,
    /// Text encoder: the configuration's own (embedded), frozen CLIP ViT-B/32 (counted from its
    /// architecture: no weights needed), or none.
    #[arg(long, value_enum)]
    pub text: Option<TextChoice>,
    /// CLIP weights file (implies `--text clip`; only recorded, not read, by the summary).
    #[arg(long)]
    pub clip_weights: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TextChoice {
    Embedded,
    Clip,
    None,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        ModelCommand::Summary(a) => summary(a),
    }
}

fn summary(args: SummaryArgs) -> anyhow::Result<()> {
    if let Ok(preset) = BaselinePreset::by_name(&args.config) {
        if args.text.is_some() || args.clip_weights.is_some() {
            anyhow::bail!("--text and --clip-weights apply to PD presets, not to a baseline");
        }
        return baseline_summary(&preset.config(), args.json);
    }
    let mut config = PdConfig::by_name(&args.config)?;
    let text = match (args.text, &args.clip_weights) {
        (Some(TextChoice::Embedded), Some(_)) | (Some(TextChoice::None), Some(_)) => {
            anyhow::bail!("--clip-weights only goes with --text clip")
        }
        (Some(TextChoice::Clip), _) | (None, Some(_)) => TextChoice::Clip,
        (Some(choice), None) => choice,
        (None, None) => TextChoice::Embedded,
    };
    match text {
        TextChoice::Clip => {
            config = config.with_clip(args.clip_weights.clone().unwrap_or_default());
        }
        TextChoice::None => {
            config.text = TextEncoderConfig::None {
                context_dim: config.text_context_dim(),
            };
        }
        TextChoice::Embedded => {}
    }
    let counts = config.parameter_counts()?;
    let flops = config.window_flops();
    if args.json {
        print_json(&config, text, &counts, &flops)?;
    } else {
        print_table(&config, text, &counts, &flops);
    }
    Ok(())
}

/// A baseline's parameters (network, loss) and FLOPs per window.
fn baseline_summary(config: &BaselineConfig, json: bool) -> anyhow::Result<()> {
    let counts = config.parameter_counts()?;
    let flops = config.window_flops()?;
    let input = &config.input;
    if json {
        let value = json!({
            "config": config.name,
            "kind": "baseline",
            "network_params": counts.network,
            "loss_params": counts.loss,
            "total_params": counts.network,
            "f32_bytes": counts.total * F32_BYTES,
            "total_flops": flops,
            "rate_hz": input.rate_hz,
            "window": input.window,
            "params_note": "total_params is the network's (PyTorch's count of the module, as the \
                            papers give it); loss_params are the loss's own learnable weights",
            "flops_note": "per window of the preset's input at batch 1 (FLOPs = 2 multiply-adds)",
        });
        println!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(());
    }
    println!("config           {} (baseline)", config.name);
    println!(
        "input            {} samples at {} Hz, {:?} frame",
        input.window, input.rate_hz, input.frame
    );
    println!("parameters");
    println!("  network        {:>12}", grouped(counts.network));
    println!(
        "  loss           {:>12}  (the loss's own learnable weights)",
        grouped(counts.loss)
    );
    println!(
        "  total          {:>12}  ({:.1} MB of f32 with the loss's)",
        grouped(counts.network),
        (counts.total * F32_BYTES) as f64 / 1e6
    );
    println!("FLOPs per window (batch 1)");
    println!("  total          {:>9.3} G", flops as f64 / 1e9);
    Ok(())
}

fn text_name(text: TextChoice) -> &'static str {
    match text {
        TextChoice::Embedded => "embedded",
        TextChoice::Clip => "clip",
        TextChoice::None => "none",
    }
}

fn objective_name(objective: Objective) -> String {
    match objective {
        Objective::Diffusion { training_timesteps } => {
            format!("diffusion (t {training_timesteps})")
        }
        Objective::Regression => "regression".to_string(),
    }
}

fn print_json(
    config: &PdConfig,
    text: TextChoice,
    counts: &ParameterCounts,
    flops: &WindowFlops,
) -> anyhow::Result<()> {
    let value = json!({
        "config": config.name,
        "objective": objective_name(config.objective),
        "text": text_name(text),
        "context_dim": config.unet.cross_attention_dim,
        "unet_params": counts.unet,
        "vae_encoder_params": counts.vae_encoder,
        "text_encoder_params": counts.text_encoder,
        "loss_params": counts.loss_weights,
        "total_params": counts.total,
        "f32_bytes": counts.total * F32_BYTES,
        "unet_flops": flops.unet,
        "vae_encoder_flops": flops.vae_encoder,
        "total_flops": flops.total,
        "flops_note": "per window, one denoising pass at batch 1 (FLOPs = 2 multiply-adds); \
                       text encoding runs once per distinct prompt and is cached, not counted; \
                       T inference steps cost T UNet passes",
    });
    println!("{}", serde_json::to_string_pretty(&value)?);
    Ok(())
}

fn print_table(config: &PdConfig, text: TextChoice, c: &ParameterCounts, f: &WindowFlops) {
    let g = |v: u64| v as f64 / 1e9;
    println!("config           {}", config.name);
    println!("objective        {}", objective_name(config.objective));
    println!("text encoder     {}", text_name(text));
    println!("context width    {}", config.unet.cross_attention_dim);
    println!("parameters");
    println!("  unet           {:>12}", grouped(c.unet));
    println!("  vae encoder    {:>12}", grouped(c.vae_encoder));
    println!("  text encoder   {:>12}", grouped(c.text_encoder));
    println!("  loss weights   {:>12}", grouped(c.loss_weights));
    println!(
        "  total          {:>12}  ({:.1} MB of f32)",
        grouped(c.total),
        (c.total * F32_BYTES) as f64 / 1e6
    );
    println!("FLOPs per window (one denoising pass, batch 1)");
    println!("  unet           {:>9.3} G", g(f.unet));
    println!("  vae encoder    {:>9.3} G", g(f.vae_encoder));
    println!("  total          {:>9.3} G", g(f.total));
    println!("text encoding runs once per distinct prompt (cached) and is not counted;");
    println!("T inference steps cost T UNet passes and one VAE encoding.");
}

/// `1234567` → `1,234,567`.
fn grouped(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, ch) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(ch);
    }
    out
}
