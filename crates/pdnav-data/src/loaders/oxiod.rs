//! OxIOD (Oxford Inertial Odometry Dataset): iPhone CoreMotion `imuN.csv` (16 columns) with
//! Vicon `viN.csv` (9 columns), both headerless, already synchronised at 100 Hz (`syn/`).
//!
//! What this loader does, in order (docs/DATA.md has the table and the reasons):
//! 1. Reads both files. Pairs whose lengths differ by at most [`MAX_LAG_SAMPLES`] rows are cut to
//!    the shorter one (reported); larger differences are an error. The `Time` column is printed
//!    as a constant, so rows are taken as 100 Hz samples.
//! 2. Repairs short runs of missing values and of *held* rows (a row repeating its predecessor
//!    exactly: a sample dropped while synchronising), by interpolation; long runs are errors.
//! 3. Converts the IMU: specific force `−(gravity + userAcceleration)·9.81` (iOS sign), gyro
//!    as is, CoreMotion attitude from roll/pitch/yaw.
//! 4. Calibrates: the Vicon body frame is not the IMU frame. The fixed IMU-to-body rotation and
//!    the lag come from fitting the gyro to the body rate of the Vicon quaternions (x, y, z, w)
//!    (`imu_to_body`), excluding samples near steps faster than
//!    [`VICON_GLITCH_RATE_RAD_S`]; then the glitches are found with the calibrated gyro
//!    (`glitch`) and the fit is repeated without them.
//! 5. Re-pairs the streams by the lag, repairs the glitched (and missing or held) Vicon poses
//!    (positions by linear interpolation, orientations along the calibrated gyro between the good
//!    neighbours, `glitch::bridge`), and builds the ground truth `q_vicon · R_imu→body`
//!    with its labels.
//! 6. The `device` orientation is the CoreMotion attitude turned about z so that its heading
//!    matches the ground truth at the first good sample; `ground-truth` (the default, as in the
//!    authors' code) is the calibrated Vicon orientation.
//!
//! Unlike the authors' loader, nothing is trimmed from the start (`_first_motion`), and the
//! placement comes from the folder (their prompt always received an empty placement).

use std::path::{Component, Path};

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::QuatOrder;

use super::detect::oxiod_partner;
use super::heading::align_heading;
use super::imu_to_body::{self, ImuToBody};
use super::levelling::levelling;
use super::options::LoadOptions;
use super::repair::{check_runs, fill_quat, fill_vec3, record};
use super::table::{read_table, Table};
use super::{coremotion, glitch};
use crate::error::InFile;
use crate::recording::{
    Calibration, CalibrationFit, CalibrationMethod, GroundTruth, Metadata, OrientationSource,
    Provenance, Recording, Repair, RepairKind,
};
use crate::{Error, Result};

/// Columns of `imuN.csv`: time, attitude roll/pitch/yaw (rad), rotation rate xyz (rad/s),
/// gravity xyz (g), user acceleration xyz (g), magnetic field xyz (µT).
pub const IMU_COLUMNS: usize = 16;
/// Columns of `viN.csv`: time, header (sequence number), translation xyz (m), rotation x, y, z, w.
pub const VI_COLUMNS: usize = 9;
/// The rate of the synchronised files.
pub const NATIVE_RATE_HZ: f64 = 100.0;
/// Lags searched by the calibration, in samples either way (±0.2 s).
pub const MAX_LAG_SAMPLES: i64 = 20;
/// A Vicon step faster than this (rad/s) is no pedestrian turning; its neighbourhood is kept out
/// of the calibration fit.
pub const VICON_GLITCH_RATE_RAD_S: f64 = 20.0;
/// Samples excluded on each side of such a step.
pub const GLITCH_DILATION: usize = 3;
/// Longest run of missing or held IMU rows repaired by interpolation (s).
pub const MAX_IMU_REPAIR_S: f64 = 0.1;
/// Longest run of missing, held or glitched Vicon rows repaired by interpolation (s).
pub const MAX_GT_REPAIR_S: f64 = 2.0;
/// Above this fraction of glitched Vicon samples the calibration is not trusted.
pub const MAX_GLITCH_FRACTION: f64 = 0.2;
/// The phone of the main OxIOD recordings.
pub const DEFAULT_DEVICE: &str = "iPhone 7 Plus";

const ATTITUDE: usize = 1;
const GYRO: usize = 4;
const GRAVITY: usize = 7;
const USER_ACC: usize = 10;
const POSITION: usize = 2;
const ROTATION: usize = 5;

/// Loads the pair `imuN.csv` + `viN.csv`, given the IMU file or a folder holding one pair.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Recording> {
    let imu = if path.is_dir() {
        let pairs = super::detect::oxiod_pairs(path)?;
        match pairs.as_slice() {
            [one] => one.clone(),
            [] => return Err(Error::file(path, "no OxIOD imuN.csv with its viN.csv here")),
            _ => {
                return Err(Error::file(
                    path,
                    format!("holds {} OxIOD pairs; give one imuN.csv", pairs.len()),
                ))
            }
        }
    } else {
        path.to_path_buf()
    };
    let vi = oxiod_partner(&imu)
        .ok_or_else(|| Error::file(&imu, "not an OxIOD imuN.csv with a viN.csv beside it"))?;
    load_pair(&imu, &vi, options)
}

/// Loads an explicit IMU / Vicon file pair.
pub fn load_pair(imu_path: &Path, vi_path: &Path, options: &LoadOptions) -> Result<Recording> {
    let mut imu = read_table(imu_path, IMU_COLUMNS)?;
    let mut vi = read_table(vi_path, VI_COLUMNS)?;
    let mut repairs = Vec::new();
    match_lengths(&mut imu, &mut vi, &mut repairs)?;
    let n = imu.rows();
    let t: Vec<f64> = (0..n).map(|i| i as f64 / NATIVE_RATE_HZ).collect();

    let imu_data = ImuData::read(&imu, &t, &mut repairs)?;
    let vicon = Vicon::read(&vi, &t, &mut repairs)?;

    // Calibration, pass 1: keep the neighbourhoods of impossible Vicon steps out of the fit.
    let body_rate = imu_to_body::body_rate(&vicon.q, &t).in_file(vi_path)?;
    let mut exclude =
        imu_to_body::flag_fast_steps(&body_rate, VICON_GLITCH_RATE_RAD_S, GLITCH_DILATION);
    exclude
        .iter_mut()
        .zip(&vicon.repaired)
        .for_each(|(e, r)| *e |= r);
    let start = exclude.iter().position(|e| !e).ok_or_else(|| {
        Error::file(
            vi_path,
            "every Vicon sample is suspect; nothing to calibrate on",
        )
    })?;
    let fit = |exclude: &[bool]| {
        imu_to_body::estimate(
            &body_rate,
            &imu_data.gyro,
            exclude,
            &imu_data.repaired,
            MAX_LAG_SAMPLES,
        )
        .in_file(vi_path)
    };
    let mut cal = fit(&exclude)?;
    // Pass 2: with the gyro calibrated, find the glitches themselves and fit again without them.
    let mut pairing = Pairing::new(n, cal.lag);
    let mut glitches = find_glitches(&t, &vicon, &imu_data, &cal, &pairing, start);
    for _ in 0..2 {
        let mut exclude2 = exclude.clone();
        for (k, g) in glitches.iter().enumerate() {
            exclude2[pairing.gt_row(k)] |= g;
        }
        let refit = fit(&exclude2)?;
        let same_lag = refit.lag == cal.lag;
        cal = refit;
        pairing = Pairing::new(n, cal.lag);
        glitches = find_glitches(&t, &vicon, &imu_data, &cal, &pairing, start);
        if same_lag {
            break;
        }
    }
    check_calibration(vi_path, &cal, &glitches)?;

    // Re-pair by the lag and repair the glitched (and the missing or held) poses: positions
    // linearly, orientations along the calibrated gyro.
    let m = pairing.len;
    let tk: Vec<f64> = (0..m).map(|k| t[pairing.imu_row(k)]).collect();
    let lines: Vec<usize> = (0..m).map(|k| vi.lines[pairing.gt_row(k)]).collect();
    let bridged: Vec<bool> = (0..m)
        .map(|k| glitches[k] || vicon.repaired[pairing.gt_row(k)])
        .collect();
    check_runs(
        vi_path,
        "glitched or missing Vicon poses",
        &tk,
        &lines,
        &bridged,
        MAX_GT_REPAIR_S,
    )?;
    let mut position: Vec<Vector3<f64>> = (0..m).map(|k| vicon.p[pairing.gt_row(k)]).collect();
    let mut body: Vec<UnitQuaternion<f64>> = (0..m).map(|k| vicon.q[pairing.gt_row(k)]).collect();
    fill_vec3(&tk, &mut position, &bridged).in_file(vi_path)?;
    glitch::bridge(
        &tk,
        &mut body,
        &bridged,
        &predicted_body_rate(&imu_data, &cal, &pairing),
    );
    repairs.extend(record(RepairKind::GroundTruthGlitch, vi_path, &glitches));
    if cal.lag != 0 {
        // Each file loses |lag| rows at one end: the IMU at the start (lag > 0) or the end.
        let unpaired = cal.lag.unsigned_abs() as usize;
        for file in [imu_path, vi_path] {
            repairs.push(Repair {
                kind: RepairKind::UnpairedByLag,
                file: file.to_path_buf(),
                samples: unpaired,
                longest_run: unpaired,
            });
        }
    }
    let gt_orientation: Vec<UnitQuaternion<f64>> = body.iter().map(|q| q * cal.rotation).collect();
    // The Vicon world levelled onto gravity (loaders/levelling.rs): positions and orientations
    // turned alike, so labels and inputs stay in one world.
    let level = levelling(
        &gt_orientation,
        &(0..m)
            .map(|k| imu_data.specific_force[pairing.imu_row(k)])
            .collect::<Vec<_>>(),
    );
    let position: Vec<Vector3<f64>> = position.iter().map(|p| level * p).collect();
    let gt_orientation: Vec<UnitQuaternion<f64>> =
        gt_orientation.iter().map(|q| level * q).collect();
    let ground_truth = GroundTruth::from_poses(&tk, position, gt_orientation).in_file(vi_path)?;

    let first_good = glitches.iter().position(|g| !g).unwrap_or(0);
    let device_orientation = device_orientation(
        &imu_data.attitude,
        &pairing,
        &ground_truth.orientation,
        first_good,
    );
    let source = options
        .orientation
        .unwrap_or(OrientationSource::GroundTruth);
    let orientation = match source {
        OrientationSource::GroundTruth => ground_truth.orientation.clone(),
        OrientationSource::Device => device_orientation,
    };
    let pick = |x: &[Vector3<f64>]| (0..m).map(|k| x[pairing.imu_row(k)]).collect::<Vec<_>>();
    Recording::from_device_frame(
        tk,
        pick(&imu_data.specific_force),
        pick(&imu_data.gyro),
        orientation,
        source,
        Some(ground_truth),
        metadata_from_path(imu_path),
        Provenance {
            files: vec![imu_path.to_path_buf(), vi_path.to_path_buf()],
            native_rate_hz: NATIVE_RATE_HZ,
            calibration: Calibration {
                imu_to_body: cal.rotation,
                imu_lag_s: cal.lag as f64 / NATIVE_RATE_HZ,
                method: CalibrationMethod::Estimated(CalibrationFit {
                    lag_samples: cal.lag,
                    lags_searched: (-MAX_LAG_SAMPLES, MAX_LAG_SAMPLES),
                    gyro_bias_body: cal.bias_body,
                    median_residual_rad_s: cal.median_residual,
                    samples_used: cal.samples_used,
                    samples_excluded: cal.samples_excluded,
                }),
            },
            repairs,
            notes: Vec::new(),
        },
    )
    .in_file(imu_path)
}

/// Cuts the longer file of a slightly unequal pair to the shorter one.
fn match_lengths(imu: &mut Table, vi: &mut Table, repairs: &mut Vec<Repair>) -> Result<()> {
    let (a, b) = (imu.rows(), vi.rows());
    if a == b {
        return Ok(());
    }
    let diff = a.abs_diff(b);
    if diff as i64 > MAX_LAG_SAMPLES {
        return Err(Error::file(
            &vi.path,
            format!(
                "has {b} rows but {} has {a}; synchronised OxIOD pairs have equal lengths \
                 (at most {MAX_LAG_SAMPLES} rows of difference are cut off and reported)",
                imu.path.display()
            ),
        ));
    }
    let longer = if a > b { &mut *imu } else { &mut *vi };
    longer.truncate(a.min(b));
    repairs.push(Repair {
        kind: RepairKind::LengthMismatch,
        file: longer.path.clone(),
        samples: diff,
        longest_run: diff,
    });
    Ok(())
}

/// Rows that repeat the previous complete row exactly in `columns` (a held sample).
fn held_rows(table: &Table, columns: std::ops::Range<usize>) -> Vec<bool> {
    (0..table.rows())
        .map(|i| {
            i > 0
                && table.complete[i]
                && table.complete[i - 1]
                && table.row(i)[columns.clone()] == table.row(i - 1)[columns.clone()]
        })
        .collect()
}

/// Flags missing and held rows, checks their runs and records the repairs; returns the flags.
fn flag_rows(
    table: &Table,
    t: &[f64],
    held_columns: std::ops::Range<usize>,
    max_s: f64,
    repairs: &mut Vec<Repair>,
) -> Result<Vec<bool>> {
    let missing: Vec<bool> = table.complete.iter().map(|c| !c).collect();
    let held = held_rows(table, held_columns);
    let flagged: Vec<bool> = missing.iter().zip(&held).map(|(a, b)| *a || *b).collect();
    check_runs(
        &table.path,
        "missing or repeated samples",
        t,
        &table.lines,
        &flagged,
        max_s,
    )?;
    repairs.extend(record(RepairKind::MissingValues, &table.path, &missing));
    repairs.extend(record(RepairKind::HeldSamples, &table.path, &held));
    Ok(flagged)
}

/// The IMU file in the device frame, repaired.
struct ImuData {
    specific_force: Vec<Vector3<f64>>,
    gyro: Vec<Vector3<f64>>,
    attitude: Vec<UnitQuaternion<f64>>,
    repaired: Vec<bool>,
}

impl ImuData {
    fn read(table: &Table, t: &[f64], repairs: &mut Vec<Repair>) -> Result<ImuData> {
        let repaired = flag_rows(table, t, 1..IMU_COLUMNS, MAX_IMU_REPAIR_S, repairs)?;
        let n = table.rows();
        let (mut f, mut w, mut att) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for (i, &skip) in repaired.iter().enumerate() {
            let r = table.row(i);
            if skip {
                f.push(Vector3::zeros());
                w.push(Vector3::zeros());
                att.push(UnitQuaternion::identity());
            } else {
                f.push(coremotion::specific_force(
                    table.vec3(i, GRAVITY),
                    table.vec3(i, USER_ACC),
                ));
                w.push(table.vec3(i, GYRO));
                att.push(coremotion::attitude(
                    r[ATTITUDE],
                    r[ATTITUDE + 1],
                    r[ATTITUDE + 2],
                ));
            }
        }
        fill_vec3(t, &mut f, &repaired).in_file(&table.path)?;
        fill_vec3(t, &mut w, &repaired).in_file(&table.path)?;
        fill_quat(t, &mut att, &repaired).in_file(&table.path)?;
        Ok(ImuData {
            specific_force: f,
            gyro: w,
            attitude: att,
            repaired,
        })
    }
}

/// The Vicon file: body -> Vicon-world orientations and positions, missing and held rows
/// repaired.
struct Vicon {
    p: Vec<Vector3<f64>>,
    q: Vec<UnitQuaternion<f64>>,
    repaired: Vec<bool>,
}

impl Vicon {
    fn read(table: &Table, t: &[f64], repairs: &mut Vec<Repair>) -> Result<Vicon> {
        let repaired = flag_rows(table, t, POSITION..VI_COLUMNS, MAX_GT_REPAIR_S, repairs)?;
        let n = table.rows();
        let (mut p, mut q) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for (i, &skip) in repaired.iter().enumerate() {
            if skip {
                p.push(Vector3::zeros());
                q.push(UnitQuaternion::identity());
            } else {
                p.push(table.vec3(i, POSITION));
                q.push(table.quat(i, ROTATION, QuatOrder::Xyzw, "rotation x,y,z,w")?);
            }
        }
        fill_vec3(t, &mut p, &repaired).in_file(&table.path)?;
        fill_quat(t, &mut q, &repaired).in_file(&table.path)?;
        Ok(Vicon { p, q, repaired })
    }
}

/// Row pairing after the lag: recording sample k holds Vicon row `first_gt + k` and IMU row
/// `first_gt + k + lag`.
struct Pairing {
    first_gt: usize,
    lag: i64,
    len: usize,
}

impl Pairing {
    fn new(rows: usize, lag: i64) -> Pairing {
        let first_gt = (-lag).max(0) as usize;
        let end_gt = (rows as i64 - lag.max(0)).max(0) as usize;
        Pairing {
            first_gt,
            lag,
            len: end_gt.saturating_sub(first_gt),
        }
    }

    fn gt_row(&self, k: usize) -> usize {
        self.first_gt + k
    }

    fn imu_row(&self, k: usize) -> usize {
        (self.gt_row(k) as i64 + self.lag) as usize
    }
}

/// Glitch flags per recording sample, from the gyro-tracked Vicon orientation.
fn find_glitches(
    t: &[f64],
    vicon: &Vicon,
    imu: &ImuData,
    cal: &ImuToBody,
    pairing: &Pairing,
    start_gt_row: usize,
) -> Vec<bool> {
    let m = pairing.len;
    let tk: Vec<f64> = (0..m).map(|k| t[pairing.gt_row(k)]).collect();
    let q: Vec<_> = (0..m).map(|k| vicon.q[pairing.gt_row(k)]).collect();
    let p: Vec<_> = (0..m).map(|k| vicon.p[pairing.gt_row(k)]).collect();
    let predicted = predicted_body_rate(imu, cal, pairing);
    let start = start_gt_row
        .saturating_sub(pairing.first_gt)
        .min(m.saturating_sub(1));
    glitch::detect(&tk, &q, &p, &predicted, start)
}

/// The body rate the calibrated gyro predicts at every recording sample: `R ω_imu + b`.
fn predicted_body_rate(imu: &ImuData, cal: &ImuToBody, pairing: &Pairing) -> Vec<Vector3<f64>> {
    (0..pairing.len)
        .map(|k| cal.rotation * imu.gyro[pairing.imu_row(k)] + cal.bias_body)
        .collect()
}

fn check_calibration(vi_path: &Path, cal: &ImuToBody, glitches: &[bool]) -> Result<()> {
    if cal.lag.abs() == MAX_LAG_SAMPLES {
        return Err(Error::file(
            vi_path,
            format!(
                "the IMU/Vicon lag estimate hit the search limit ({} samples): the files do not \
                 look synchronised (use the syn/ files)",
                cal.lag
            ),
        ));
    }
    let count = glitches.iter().filter(|g| **g).count();
    let fraction = count as f64 / glitches.len().max(1) as f64;
    if fraction > MAX_GLITCH_FRACTION {
        return Err(Error::file(
            vi_path,
            format!(
                "{count} of {} Vicon samples disagree with the calibrated gyro (median fit \
                 residual {:.3} rad/s, lag {}): the calibration failed",
                glitches.len(),
                cal.median_residual,
                cal.lag
            ),
        ));
    }
    Ok(())
}

/// The CoreMotion attitude, turned about the vertical so that its heading equals the ground
/// truth's at sample `k0` ([`super::heading`]: only the heading is free between the two
/// gravity-aligned frames; aligning the full rotation, as RoNIN does, would tilt the mean specific
/// force of these recordings).
fn device_orientation(
    attitude: &[UnitQuaternion<f64>],
    pairing: &Pairing,
    gt: &[UnitQuaternion<f64>],
    k0: usize,
) -> Vec<UnitQuaternion<f64>> {
    let paired: Vec<_> = (0..pairing.len)
        .map(|k| attitude[pairing.imu_row(k)])
        .collect();
    align_heading(&paired, &(gt[k0] * paired[k0].inverse()))
}

/// Prompt metadata from the OxIOD folder layout (`<placement>/dataK/syn/imuN.csv`,
/// `multi users/userK/...`, `multi devices/<phone>/...`, `large scale/floorK/...`, and the motion
/// folders `running/` and `slow walking/`, which are handheld).
pub fn metadata_from_path(imu: &Path) -> Metadata {
    let parts: Vec<String> = imu
        .components()
        .filter_map(|c| match c {
            Component::Normal(s) => s.to_str().map(str::to_owned),
            _ => None,
        })
        .collect();
    let mut meta = Metadata {
        dataset: "OxIOD".into(),
        sequence: String::new(),
        person: None,
        action: Some("walking".into()),
        device: Some(DEFAULT_DEVICE.into()),
        placement: None,
        environment: None,
        annotation: Some("VICON".into()),
    };
    let known = [
        "handbag",
        "handheld",
        "pocket",
        "trolley",
        "running",
        "slow walking",
        "multi users",
        "multi devices",
        "large scale",
    ];
    let Some(at) = parts.iter().rposition(|p| known.contains(&p.as_str())) else {
        meta.sequence = sequence_name(&parts);
        return meta;
    };
    let next = parts.get(at + 1).cloned();
    match parts[at].as_str() {
        "running" | "slow walking" => {
            meta.action = Some(parts[at].clone());
            meta.placement = Some("handheld".into());
        }
        "multi users" => {
            meta.person = next;
            meta.placement = Some("handheld".into());
        }
        "multi devices" => {
            meta.device = next;
            meta.placement = Some("handheld".into());
        }
        "large scale" => {
            meta.environment = next;
            meta.placement = Some("handheld".into());
        }
        placement => meta.placement = Some(placement.into()),
    }
    meta.sequence = sequence_name(&parts[at..]);
    meta
}

/// `handheld/data1/imu2` from `[handheld, data1, syn, imu2.csv]`.
fn sequence_name(parts: &[String]) -> String {
    parts
        .iter()
        .filter(|p| p.as_str() != "syn")
        .map(|p| p.strip_suffix(".csv").unwrap_or(p))
        .collect::<Vec<_>>()
        .join("/")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metadata_follows_the_folders() {
        let m = metadata_from_path(Path::new("/d/oxiod/handheld/data1/syn/imu2.csv"));
        assert_eq!(m.placement.as_deref(), Some("handheld"));
        assert_eq!(m.sequence, "handheld/data1/imu2");
        assert_eq!(m.person, None);
        let m = metadata_from_path(Path::new("x/multi users/user2/syn/imu4.csv"));
        assert_eq!(m.person.as_deref(), Some("user2"));
        assert_eq!(m.placement.as_deref(), Some("handheld"));
        let m = metadata_from_path(Path::new("x/running/data3/syn/imu1.csv"));
        assert_eq!(m.action.as_deref(), Some("running"));
        let m = metadata_from_path(Path::new("x/multi devices/iPhone 6/syn/imu1.csv"));
        assert_eq!(m.device.as_deref(), Some("iPhone 6"));
        let m = metadata_from_path(Path::new("imu1.csv"));
        assert_eq!((m.placement, m.sequence.as_str()), (None, "imu1"));
    }

    #[test]
    fn pairing_drops_the_rows_without_a_partner() {
        let p = Pairing::new(10, 3);
        assert_eq!(
            (p.len, p.gt_row(0), p.imu_row(0), p.imu_row(p.len - 1)),
            (7, 0, 3, 9)
        );
        let p = Pairing::new(10, -2);
        assert_eq!(
            (p.len, p.gt_row(0), p.imu_row(0), p.gt_row(p.len - 1)),
            (8, 2, 0, 9)
        );
    }
}
