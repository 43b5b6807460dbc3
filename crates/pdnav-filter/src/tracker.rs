//! [`run`]: drives the filter over a whole IMU stream (TLIO's `ImuTracker`), asking the
//! measurement source for a displacement at every clone once a window of clones exists.

use nalgebra::{DMatrix, SVector, UnitQuaternion, Vector3};
use pdnav_core::trajectory::Trajectory;

use crate::config::{Cadence, EkfConfig, TIME_TOLERANCE_S};
use crate::imu::{self, ImuSample};
use crate::init::Initialization;
use crate::measurement::{local_window, MeasurementSource};
use crate::propagation::{propagate, propagate_state, propagate_with_clone, Noise};
use crate::state::{FilterState, Imu, NavState, BA, BG, POS, THETA, VEL};
use crate::update::{update, Applied, Gate, UpdateOutcome};
use crate::{Error, Result};

/// A block of the evolving error state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Block {
    /// δθ: world-frame rotation error, z being yaw (rad).
    Attitude,
    Velocity,
    Position,
    GyroBias,
    AccelBias,
}

impl Block {
    fn offset(self) -> usize {
        match self {
            Block::Attitude => THETA,
            Block::Velocity => VEL,
            Block::Position => POS,
            Block::GyroBias => BG,
            Block::AccelBias => BA,
        }
    }
}

/// The filter's evolving state after one IMU sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackPoint {
    /// Time of the IMU sample (s).
    pub t: f64,
    /// Orientation world ← body.
    pub orientation: UnitQuaternion<f64>,
    pub velocity: Vector3<f64>,
    pub position: Vector3<f64>,
    pub gyro_bias: Vector3<f64>,
    pub accel_bias: Vector3<f64>,
    /// Diagonal of the evolving state's covariance: δθ (rad², world frame), δv, δp, δb_g, δb_a.
    pub variance: SVector<f64, 15>,
}

impl TrackPoint {
    /// Standard deviations of one block.
    pub fn std(&self, block: Block) -> Vector3<f64> {
        self.variance.fixed_rows::<3>(block.offset()).map(f64::sqrt)
    }
}

/// One window's measurement and what became of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpdateRecord {
    /// Time of the IMU sample at which the update ran (s).
    pub t: f64,
    /// The window, clone i to clone j (s).
    pub t_i: f64,
    pub t_j: f64,
    pub outcome: UpdateOutcome,
    /// `rᵀS⁻¹r` (before any inflation), where it was computed.
    pub chi2: Option<f64>,
}

/// How many updates ended each way.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    pub applied: usize,
    /// Failed the gate and applied with an inflated covariance.
    pub inflated: usize,
    pub rejected_by_gate: usize,
    /// Dropped for |cos β| < 1e-5.
    pub singular: usize,
    pub no_measurement: usize,
}

/// A filtered track: one point per IMU sample (the first being the initial state).
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    pub points: Vec<TrackPoint>,
    pub updates: Vec<UpdateRecord>,
    /// The joint covariance after the last sample, clones first (`6N + 15` square).
    pub final_covariance: DMatrix<f64>,
}

impl Track {
    /// Positions and orientations as a pdnav-core trajectory, ready for its metrics.
    pub fn trajectory(&self) -> Trajectory {
        Trajectory {
            t: self.points.iter().map(|p| p.t).collect(),
            p: self.points.iter().map(|p| p.position).collect(),
            q: Some(self.points.iter().map(|p| p.orientation).collect()),
        }
    }

    pub fn counters(&self) -> Counters {
        let mut c = Counters::default();
        for u in &self.updates {
            *match u.outcome {
                UpdateOutcome::Applied => &mut c.applied,
                UpdateOutcome::Inflated => &mut c.inflated,
                UpdateOutcome::Rejected => &mut c.rejected_by_gate,
                UpdateOutcome::Singular => &mut c.singular,
                UpdateOutcome::NoMeasurement => &mut c.no_measurement,
            } += 1;
        }
        c
    }
}

/// Filters a whole IMU stream (body frame, time-sorted, at least the source's rate) from `init`,
/// updating with `source`'s displacement at every clone, clone i being one window before the
/// newest clone j.
///
/// Clones are taken every `1 / update_freq_hz` from the first sample. The first update is one
/// window after the start; from then on the filter keeps one window of clones.
pub fn run(
    samples: &[ImuSample],
    init: &Initialization,
    config: &EkfConfig,
    source: &mut dyn MeasurementSource,
) -> Result<Track> {
    let cadence = config.cadence(source.window_seconds(), source.sample_rate_hz())?;
    imu::validate(samples, cadence.sample_period)?;
    let (first, last) = (&samples[0], &samples[samples.len() - 1]);
    let window = cadence.clones_per_window as f64 * cadence.clone_period;
    if last.t - first.t + TIME_TOLERANCE_S < window {
        return Err(Error::imu(
            samples.len() - 1,
            format!(
                "the stream spans {} s, less than one {window} s measurement window: the filter \
                 would never be updated",
                last.t - first.t
            ),
        ));
    }

    let nav = init.initial_state(first)?;
    let mut state = FilterState::new(first.t, Imu::from(&nav), config);
    let noise = Noise::new(config);
    let gravity = Vector3::new(0.0, 0.0, -config.g_norm);
    let mut updater = Updater {
        gate: Gate::default(),
        first_update: true,
        init,
        cadence,
        config,
    };
    let mut next_clone = 0_usize;
    let mut points = Vec::with_capacity(samples.len());
    let mut updates = Vec::new();
    points.push(track_point(&state));
    for (k, s) in samples.iter().enumerate().skip(1) {
        let dt = s.t - state.t;
        let step = propagate(&state.imu, &s.gyro, &s.acc, &gravity, dt);
        let t_clone = first.t + next_clone as f64 * cadence.clone_period;
        if t_clone <= s.t + TIME_TOLERANCE_S {
            let dt_clone = (t_clone - state.t).clamp(0.0, dt);
            let partial = propagate(&state.imu, &s.gyro, &s.acc, &gravity, dt_clone);
            propagate_with_clone(&mut state, &step, &partial, t_clone, s.t, dt, &noise);
            next_clone += 1;
            if let Some(record) = updater.process(&mut state, &samples[..=k], source)? {
                updates.push(record);
            }
        } else {
            propagate_state(&mut state, &step, s.t, dt, &noise);
        }
        points.push(track_point(&state));
    }
    Ok(Track {
        points,
        updates,
        final_covariance: state.covariance,
    })
}

/// What the update step carries between clones.
struct Updater<'a> {
    gate: Gate,
    first_update: bool,
    init: &'a Initialization,
    cadence: Cadence,
    config: &'a EkfConfig,
}

impl Updater<'_> {
    /// TLIO's `_process_update`: once there is a window of clones, measure between clone i and
    /// the newest clone j, update, and marginalise every clone up to and including i (whatever
    /// became of the measurement).
    fn process(
        &mut self,
        state: &mut FilterState,
        samples: &[ImuSample],
        source: &mut dyn MeasurementSource,
    ) -> Result<Option<UpdateRecord>> {
        let n = state.clones.len();
        let m = self.cadence.clones_per_window;
        if n <= m {
            return Ok(None);
        }
        let (i, j) = (n - 1 - m, n - 1);
        if std::mem::take(&mut self.first_update) {
            self.init.reset_at_first_update(state, self.config)?;
        }
        let window = local_window(
            samples,
            &state.clones[i],
            state.clones[j].t,
            &state.imu.bg,
            &self.cadence,
            self.config,
        );
        let (t_i, t_j) = (window.t_i, window.t_j);
        let applied = match source.measure(&window)? {
            None => Applied {
                outcome: UpdateOutcome::NoMeasurement,
                chi2: None,
            },
            Some(z) => {
                let r = z.scaled_covariance(self.config, t_i, t_j)?;
                update(
                    state,
                    &mut self.gate,
                    (i, j),
                    &z.displacement,
                    &r,
                    self.config,
                )?
            }
        };
        state.marginalize_through(i);
        if !(NavState::from(&state.imu).is_finite()
            && state.covariance.diagonal().iter().all(|v| v.is_finite()))
        {
            return Err(Error::Numerical {
                t: state.t,
                msg: format!("the state is no longer finite after window [{t_i}, {t_j}] s"),
            });
        }
        Ok(Some(UpdateRecord {
            t: state.t,
            t_i,
            t_j,
            outcome: applied.outcome,
            chi2: applied.chi2,
        }))
    }
}

fn track_point(state: &FilterState) -> TrackPoint {
    let nav = NavState::from(&state.imu);
    TrackPoint {
        t: state.t,
        orientation: nav.orientation,
        velocity: nav.velocity,
        position: nav.position,
        gyro_bias: nav.gyro_bias,
        accel_bias: nav.accel_bias,
        variance: state.evolving_variance(),
    }
}
