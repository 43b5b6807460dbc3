//! `pdnav inspect PATH`: detect the format, load the recording, and report its rate, duration,
//! ground-truth path length, mean world-frame specific force and the calibration found.

use std::path::PathBuf;

use anyhow::Context;
use pdnav_data::{Format, LoadOptions, OrientationSource, RecordingSummary};

#[derive(clap::Args)]
pub struct Args {
    /// A sequence folder, or an OxIOD `imuN.csv` with its `viN.csv` beside it.
    pub path: PathBuf,
    /// The recording format (default: detected from the layout).
    #[arg(long, value_parser = super::parsers::named::<Format>())]
    pub format: Option<Format>,
    /// Orientation that rotates the IMU into the world frame (default: the dataset's, as in the
    /// authors' code).
    #[arg(long, value_parser = super::parsers::named::<OrientationSource>())]
    pub orientation: Option<OrientationSource>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let format = match args.format {
        Some(f) => f,
        None => pdnav_data::detect(&args.path)?,
    };
    let options = LoadOptions {
        orientation: args.orientation,
    };
    let recording = pdnav_data::load(&args.path, Some(format), &options)
        .with_context(|| format!("loading {} as {format}", args.path.display()))?;
    let summary = recording.summary();
    if args.json {
        let mut value = serde_json::to_value(&summary)?;
        value["format"] = serde_json::Value::from(format.name());
        println!("{}", serde_json::to_string_pretty(&value)?);
    } else {
        print_table(format, &summary);
    }
    Ok(())
}

fn print_table(format: Format, s: &RecordingSummary) {
    let f = s.mean_world_specific_force;
    let c = &s.calibration;
    println!("format           {format}");
    println!("sequence         {} / {}", s.dataset, s.sequence);
    println!(
        "samples          {} at {:.2} Hz (native {} Hz), {:.2} s",
        s.samples, s.rate_hz, s.native_rate_hz, s.duration_s
    );
    match s.path_length_m {
        Some(l) => println!("path length      {l:.2} m (ground truth)"),
        None => println!("path length      - (no ground truth)"),
    }
    println!(
        "mean world f     ({:.3}, {:.3}, {:.3}) m/s² (gravity on +z)",
        f[0], f[1], f[2]
    );
    println!("orientation      {}", s.orientation_source);
    print!(
        "calibration      {}: IMU -> body {:.2}° (w,x,y,z = {:.4}, {:.4}, {:.4}, {:.4}), IMU lag {:.3} s",
        c.method,
        c.imu_to_body_angle_deg,
        c.imu_to_body_wxyz[0],
        c.imu_to_body_wxyz[1],
        c.imu_to_body_wxyz[2],
        c.imu_to_body_wxyz[3],
        c.imu_lag_s
    );
    match (c.lag_samples, c.median_residual_rad_s) {
        (Some(lag), Some(res)) => println!(" ({lag} samples), median gyro residual {res:.3} rad/s"),
        _ => println!(),
    }
    if s.repairs.is_empty() {
        println!("repairs          none");
    }
    for r in &s.repairs {
        let name = serde_json::to_value(r.kind)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default();
        println!(
            "repair           {name}: {} samples (longest run {}) in {}",
            r.samples,
            r.longest_run,
            r.file.display()
        );
    }
    for note in &s.notes {
        println!("note             {note}");
    }
}
