//! The walked path: a [`Scenario`] of activities (standing, walking at changing speeds, stairs up
//! or down) and turns, and the [`PathSampler`] that turns it into the moving heading frame of the
//! walker at ground level, with the gait's cadence, phase and amplitude.
//!
//! Every target (speed, cadence, climb rate, gait amplitude, heading) changes along a C²
//! smootherstep ramp ([`super::profile::RampProfile`]); the horizontal position is the integral of
//! `speed · (cos ψ, sin ψ)`, so the path's acceleration `ṡ·t̂ + s·ψ̇·n̂` is exact.

use std::f64::consts::{PI, TAU};

use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use super::kinematics::{Jet, Kinematics};
use super::people::Person;
use super::profile::{HermiteIntegral, Oscillation, Ramp, RampProfile};
use crate::{Error, Result};

/// Duration of the smooth change from one segment's targets to the next (s); also the shortest
/// segment allowed, so that the changes never overlap.
pub const TRANSITION_S: f64 = 1.2;
/// Rise of one stair (m): the climb per step on stairs.
pub const STAIR_RISE_M: f64 = 0.17;
/// Tread of one stair (m): the horizontal advance per step on stairs.
pub const STAIR_TREAD_M: f64 = 0.28;
/// Gait amplitude on stairs relative to level walking: the bigger bounce of stepping up or down.
pub const STAIR_GAIT: f64 = 1.3;
/// The shortest scenario that holds a still start, some motion and a still end (s).
pub const MIN_SCENARIO_S: f64 = 20.0;
/// Frequency band of the slow heading wander that curves straight walks (Hz).
const WANDER_BAND_HZ: (f64, f64) = (0.02, 0.1);
const WANDER_TERMS: usize = 3;
/// Turn rates of pedestrians (rad/s): about 60–120 °/s.
const TURN_RATE_RAD_S: (f64, f64) = (1.05, 2.1);
const MIN_TURN_S: f64 = 0.8;
/// Random scenarios: the still start and end (s), the chances of taking stairs and of stopping
/// at each new activity (walking otherwise), and the durations of walks and stops (s).
const STILL_S: (f64, f64) = (4.0, 8.0);
const STAIRS_CHANCE: f64 = 0.12;
const STOP_CHANCE: f64 = 0.18;
const WALK_S: (f64, f64) = (8.0, 40.0);
const STOP_S: (f64, f64) = (2.0, 10.0);
/// Time left that a block of stairs needs (two flights and a landing take under 28 s).
const STAIRS_ROOM_S: f64 = 30.0;
/// Range of the heading wander's RMS (degrees).
const WANDER_DEG: (f64, f64) = (2.0, 6.0);

/// What the walker does during a segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Activity {
    Stand,
    Walk,
    StairsUp,
    StairsDown,
}

/// A stretch of constant targets; the change to them takes the first [`TRANSITION_S`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    pub activity: Activity,
    pub start_s: f64,
    pub duration_s: f64,
    /// Horizontal speed (m/s).
    pub speed_m_s: f64,
    /// Steps per second (Hz); kept at the last walking value while standing.
    pub cadence_hz: f64,
    /// Vertical speed (m/s): + up the stairs, − down.
    pub climb_m_s: f64,
    /// Gait oscillation amplitude relative to the person's preferred pace (0 standing).
    pub gait: f64,
}

impl Segment {
    /// Standing still for `duration_s` (start times are set by [`Scenario::new`]).
    pub fn stand(person: &Person, duration_s: f64) -> Segment {
        Segment {
            activity: Activity::Stand,
            start_s: 0.0,
            duration_s,
            speed_m_s: 0.0,
            cadence_hz: person.cadence_hz,
            climb_m_s: 0.0,
            gait: 0.0,
        }
    }

    /// Level walking at `speed_factor` times the person's preferred speed.
    pub fn walk(person: &Person, speed_factor: f64, duration_s: f64) -> Segment {
        let (cadence_hz, step_m) = person.pace(speed_factor);
        Segment {
            activity: Activity::Walk,
            start_s: 0.0,
            duration_s,
            speed_m_s: cadence_hz * step_m,
            cadence_hz,
            climb_m_s: 0.0,
            gait: step_m / person.step_length_m,
        }
    }

    /// One stair per step at `cadence_hz`, up or down.
    pub fn stairs(cadence_hz: f64, up: bool, duration_s: f64) -> Segment {
        Segment {
            activity: if up {
                Activity::StairsUp
            } else {
                Activity::StairsDown
            },
            start_s: 0.0,
            duration_s,
            speed_m_s: STAIR_TREAD_M * cadence_hz,
            cadence_hz,
            climb_m_s: if up { STAIR_RISE_M } else { -STAIR_RISE_M } * cadence_hz,
            gait: STAIR_GAIT,
        }
    }

    pub fn end_s(&self) -> f64 {
        self.start_s + self.duration_s
    }
}

/// A change of heading by `angle_rad` (+ left), over `duration_s` from `start_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Turn {
    pub start_s: f64,
    pub duration_s: f64,
    pub angle_rad: f64,
}

/// What the walker does over a sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    pub duration_s: f64,
    /// Heading at the start (rad from the world x axis, counter-clockwise).
    pub initial_heading_rad: f64,
    /// RMS of the slow heading wander while walking (rad).
    pub heading_wander_rad: f64,
    pub segments: Vec<Segment>,
    pub turns: Vec<Turn>,
}

/// How a placement shapes the random scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScenarioStyle {
    /// Range of walking speed factors (relative to the person's preferred speed).
    pub speed_factors: (f64, f64),
    /// Whether the scenario may take stairs (not with a trolley).
    pub stairs: bool,
}

impl Scenario {
    /// A scenario from consecutive segments (their start times are set here) and turns.
    pub fn new(
        initial_heading_rad: f64,
        heading_wander_rad: f64,
        mut segments: Vec<Segment>,
        turns: Vec<Turn>,
    ) -> Result<Scenario> {
        let mut t = 0.0;
        for s in &mut segments {
            s.start_s = t;
            t += s.duration_s;
        }
        let scenario = Scenario {
            duration_s: t,
            initial_heading_rad,
            heading_wander_rad,
            segments,
            turns,
        };
        scenario.validate()?;
        Ok(scenario)
    }

    /// Checks that segments are contiguous and long enough, turns ordered and apart, values finite.
    pub fn validate(&self) -> Result<()> {
        let bad = |msg: String| Err(Error::invalid(format!("scenario: {msg}")));
        let Some(first) = self.segments.first() else {
            return bad("no segments".into());
        };
        if first.start_s != 0.0 {
            return bad(format!(
                "the first segment starts at {} s, not 0",
                first.start_s
            ));
        }
        let mut end = 0.0;
        for (i, s) in self.segments.iter().enumerate() {
            let values = [
                s.start_s,
                s.duration_s,
                s.speed_m_s,
                s.cadence_hz,
                s.climb_m_s,
                s.gait,
            ];
            if !values.iter().all(|v| v.is_finite()) {
                return bad(format!("segment {i} has a non-finite value"));
            }
            if (s.start_s - end).abs() > 1e-9 {
                return bad(format!(
                    "segment {i} starts at {} s, the previous ends at {end} s",
                    s.start_s
                ));
            }
            if s.duration_s < TRANSITION_S {
                return bad(format!(
                    "segment {i} lasts {} s, less than the {TRANSITION_S} s transition",
                    s.duration_s
                ));
            }
            if s.speed_m_s < 0.0 || s.cadence_hz <= 0.0 || s.gait < 0.0 {
                return bad(format!(
                    "segment {i} has a negative speed or gait, or no cadence"
                ));
            }
            end = s.end_s();
        }
        if (end - self.duration_s).abs() > 1e-9 {
            return bad(format!(
                "segments end at {end} s, the scenario at {} s",
                self.duration_s
            ));
        }
        let mut free_from = f64::NEG_INFINITY;
        for (i, turn) in self.turns.iter().enumerate() {
            if ![turn.start_s, turn.duration_s, turn.angle_rad]
                .iter()
                .all(|v| v.is_finite())
                || turn.duration_s <= 0.0
            {
                return bad(format!("turn {i} has a non-finite value or no duration"));
            }
            if turn.start_s < free_from {
                return bad(format!("turn {i} starts before the previous one ends"));
            }
            free_from = turn.start_s + turn.duration_s;
        }
        if !self.initial_heading_rad.is_finite() || !self.heading_wander_rad.is_finite() {
            return bad("non-finite heading".into());
        }
        Ok(())
    }

    /// A random scenario of `duration_s`: still at the start and end, then walks at changing
    /// speeds with turns, stops (sometimes turning on the spot) and, where allowed, stairs.
    pub fn random<R: Rng>(
        person: &Person,
        style: ScenarioStyle,
        duration_s: f64,
        rng: &mut R,
    ) -> Result<Scenario> {
        if !duration_s.is_finite() || duration_s < MIN_SCENARIO_S {
            return Err(Error::invalid(format!(
                "a scenario needs at least {MIN_SCENARIO_S} s, got {duration_s}"
            )));
        }
        let end_still = rng.random_range(STILL_S.0..STILL_S.1);
        let mut plan = Planner {
            segments: vec![Segment::stand(
                person,
                rng.random_range(STILL_S.0..STILL_S.1),
            )],
            turns: Vec::new(),
            t: 0.0,
        };
        plan.t = plan.segments[0].duration_s;
        let motion_end = duration_s - end_still;
        while motion_end - plan.t >= 2.0 * TRANSITION_S {
            let left = motion_end - plan.t;
            let r: f64 = rng.random();
            let standing = plan.segments.last().map(|s| s.activity) == Some(Activity::Stand);
            if style.stairs && r < STAIRS_CHANCE && left > STAIRS_ROOM_S {
                plan.stairs(person, rng);
            } else if r < STAIRS_CHANCE + STOP_CHANCE && !standing {
                plan.stand(person, rng.random_range(STOP_S.0..STOP_S.1).min(left), rng);
            } else {
                let k = rng.random_range(style.speed_factors.0..=style.speed_factors.1);
                plan.walk(
                    person,
                    k,
                    rng.random_range(WALK_S.0..WALK_S.1).min(left),
                    rng,
                );
            }
        }
        // The still end absorbs whatever is left.
        let rest = duration_s - plan.t;
        match plan.segments.last_mut() {
            Some(last) if last.activity == Activity::Stand || rest < TRANSITION_S => {
                last.duration_s += rest
            }
            _ => plan.segments.push(Segment::stand(person, rest)),
        }
        Scenario::new(
            rng.random_range(-PI..PI),
            rng.random_range(WANDER_DEG.0..WANDER_DEG.1).to_radians(),
            plan.segments,
            plan.turns,
        )
    }
}

/// Appends activities to a scenario being drawn.
struct Planner {
    segments: Vec<Segment>,
    turns: Vec<Turn>,
    t: f64,
}

impl Planner {
    fn push(&mut self, segment: Segment) {
        self.t += segment.duration_s;
        self.segments.push(segment);
    }

    fn turn<R: Rng>(&mut self, start_s: f64, angle_rad: f64, rng: &mut R) -> f64 {
        let rate = rng.random_range(TURN_RATE_RAD_S.0..TURN_RATE_RAD_S.1);
        let duration_s = (angle_rad.abs() / rate).max(MIN_TURN_S);
        self.turns.push(Turn {
            start_s,
            duration_s,
            angle_rad,
        });
        start_s + duration_s
    }

    fn stand<R: Rng>(&mut self, person: &Person, duration_s: f64, rng: &mut R) {
        let mut duration_s = duration_s.max(TRANSITION_S);
        if rng.random_bool(0.4) {
            let angle = rng.random_range(60.0f64..180.0).to_radians() * sign(rng);
            let end = self.turn(self.t + TRANSITION_S, angle, rng);
            duration_s = duration_s.max(end + 0.5 - self.t);
        }
        self.push(Segment::stand(person, duration_s));
    }

    fn walk<R: Rng>(&mut self, person: &Person, speed_factor: f64, duration_s: f64, rng: &mut R) {
        let duration_s = duration_s.max(TRANSITION_S);
        let end = self.t + duration_s;
        let mut next = self.t + rng.random_range(2.0..10.0);
        while next + 3.0 < end {
            let degrees = if rng.random_bool(0.1) {
                180.0
            } else {
                rng.random_range(15.0..120.0)
            };
            let done = self.turn(next, f64::to_radians(degrees) * sign(rng), rng);
            next = done + rng.random_range(3.0..12.0);
        }
        // A turn may run past the segment by a little; the next segment's turns start later.
        self.push(Segment::walk(person, speed_factor, duration_s));
    }

    /// One or two flights of 10–16 stairs, with a U-turn on a slow landing between them.
    fn stairs<R: Rng>(&mut self, person: &Person, rng: &mut R) {
        let up = rng.random_bool(0.5);
        let flights = rng.random_range(1..=2);
        let cadence = person.cadence_hz * rng.random_range(0.8..0.9);
        for flight in 0..flights {
            if flight > 0 {
                let landing = self.t;
                self.push(Segment::walk(person, 0.6, 3.5));
                self.turn(landing + 0.6, PI * sign(rng), rng);
            }
            let steps = rng.random_range(10..=16) as f64;
            self.push(Segment::stairs(cadence, up, steps / cadence));
        }
    }
}

fn sign<R: Rng>(rng: &mut R) -> f64 {
    if rng.random_bool(0.5) {
        1.0
    } else {
        -1.0
    }
}

/// The walker at one instant: the heading frame at ground level and the gait's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathState {
    /// Heading frame (x forward, z up) at the walker's ground point, in the world frame.
    pub frame: Kinematics,
    /// Horizontal speed of the ground point (m/s).
    pub speed: Jet,
    /// Gait phase (rad): 2π per step.
    pub phase: Jet,
    /// Gait amplitude relative to the preferred pace.
    pub gait: Jet,
}

/// Samples a scenario at a fixed step, integrating position and gait phase as it goes.
#[derive(Debug, Clone)]
pub struct PathSampler {
    speed: RampProfile,
    cadence: RampProfile,
    climb: RampProfile,
    gait: RampProfile,
    heading: RampProfile,
    wander: Oscillation,
    x: HermiteIntegral,
    y: HermiteIntegral,
    z: HermiteIntegral,
    phase: HermiteIntegral,
    step_s: f64,
    next: usize,
}

impl PathSampler {
    /// Starts at the world origin; `rng` draws the phases of the heading wander and the initial
    /// gait phase.
    pub fn new<R: Rng>(scenario: &Scenario, step_s: f64, rng: &mut R) -> PathSampler {
        let profile = |value: fn(&Segment) -> f64| {
            let first = value(&scenario.segments[0]);
            let ramps = scenario
                .segments
                .windows(2)
                .map(|w| Ramp {
                    start_s: w[1].start_s,
                    duration_s: TRANSITION_S,
                    delta: value(&w[1]) - value(&w[0]),
                })
                .collect();
            RampProfile::new(first, ramps)
        };
        let turns = scenario
            .turns
            .iter()
            .map(|t| Ramp {
                start_s: t.start_s,
                duration_s: t.duration_s,
                delta: t.angle_rad,
            })
            .collect();
        PathSampler {
            speed: profile(|s| s.speed_m_s),
            cadence: profile(|s| s.cadence_hz),
            climb: profile(|s| s.climb_m_s),
            gait: profile(|s| s.gait),
            heading: RampProfile::new(scenario.initial_heading_rad, turns),
            wander: Oscillation::random(
                rng,
                scenario.heading_wander_rad,
                WANDER_BAND_HZ.0,
                WANDER_BAND_HZ.1,
                WANDER_TERMS,
            ),
            x: HermiteIntegral::new(0.0),
            y: HermiteIntegral::new(0.0),
            z: HermiteIntegral::new(0.0),
            phase: HermiteIntegral::new(rng.random_range(0.0..TAU)),
            step_s,
            next: 0,
        }
    }

    /// The state at the next sample (`t = k · step`, k = 0, 1, …).
    pub fn next_state(&mut self) -> PathState {
        let t = self.next as f64 * self.step_s;
        self.next += 1;
        let speed = self.speed.eval(t);
        let gait = self.gait.eval(t);
        // The wander only curves the walk: it fades out with the gait when standing.
        let heading = self.heading.eval(t) + gait * self.wander.eval(t);
        let (sin, cos) = heading.value.sin_cos();
        // d/dt [s (cos ψ, sin ψ)] = ṡ (cos ψ, sin ψ) + s ψ̇ (−sin ψ, cos ψ).
        let turn = speed.value * heading.rate;
        let vx = Jet::new(speed.value * cos, speed.rate * cos - turn * sin, 0.0);
        let vy = Jet::new(speed.value * sin, speed.rate * sin + turn * cos, 0.0);
        let x = self.x.advance(self.step_s, vx);
        let y = self.y.advance(self.step_s, vy);
        let z = self.z.advance(self.step_s, self.climb.eval(t));
        let cadence = self.cadence.eval(t);
        let phase = self.phase.advance(self.step_s, cadence * TAU);
        let frame = Kinematics {
            position: Vector3::new(x.value, y.value, z.value),
            velocity: Vector3::new(x.rate, y.rate, z.rate),
            acceleration: Vector3::new(x.accel, y.accel, z.accel),
            orientation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading.value),
            angular_velocity: Vector3::new(0.0, 0.0, heading.rate),
            angular_acceleration: Vector3::new(0.0, 0.0, heading.accel),
        };
        PathState {
            frame,
            speed,
            phase,
            gait,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn person() -> Person {
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(5);
        Person::random("sim01".into(), &mut rng)
    }

    #[test]
    fn random_scenarios_are_valid_and_start_and_end_still() {
        let p = person();
        for seed in 0..20 {
            let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(seed);
            let style = ScenarioStyle {
                speed_factors: (0.8, 1.2),
                stairs: true,
            };
            let s = Scenario::random(&p, style, 240.0, &mut rng).unwrap();
            assert!((s.duration_s - 240.0).abs() < 1e-9);
            assert_eq!(s.segments[0].activity, Activity::Stand);
            let last = s.segments.last().unwrap();
            assert_eq!(last.activity, Activity::Stand);
            assert!(last.duration_s >= 4.0, "{seed}: {last:?}");
            assert!(s.segments.iter().any(|g| g.activity == Activity::Walk));
        }
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(0);
        let style = ScenarioStyle {
            speed_factors: (1.0, 1.0),
            stairs: false,
        };
        assert!(Scenario::random(&p, style, 10.0, &mut rng).is_err());
    }

    #[test]
    fn bad_scenarios_are_rejected() {
        let p = person();
        assert!(Scenario::new(0.0, 0.0, vec![], vec![]).is_err());
        assert!(Scenario::new(0.0, 0.0, vec![Segment::stand(&p, 0.5)], vec![]).is_err());
        let turns = vec![
            Turn {
                start_s: 1.0,
                duration_s: 2.0,
                angle_rad: 1.0,
            },
            Turn {
                start_s: 2.0,
                duration_s: 1.0,
                angle_rad: 1.0,
            },
        ];
        assert!(Scenario::new(0.0, 0.0, vec![Segment::stand(&p, 5.0)], turns).is_err());
    }

    #[test]
    fn straight_walk_covers_speed_times_time() {
        let p = person();
        let s = Scenario::new(
            0.3,
            0.0,
            vec![
                Segment::stand(&p, 2.0),
                Segment::walk(&p, 1.0, 20.0),
                Segment::stand(&p, 3.0),
            ],
            vec![],
        )
        .unwrap();
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(0);
        let step = 0.005;
        let mut sampler = PathSampler::new(&s, step, &mut rng);
        let n = (s.duration_s / step) as usize + 1;
        let states: Vec<_> = (0..n).map(|_| sampler.next_state()).collect();
        let end = states.last().unwrap().frame.position;
        // The ramps up and down are symmetric smootherstep halves: each loses half its duration.
        let expected = p.speed_m_s * 20.0;
        assert!(
            (end.norm() - expected).abs() < 1e-6,
            "{} {expected}",
            end.norm()
        );
        assert!((end.y.atan2(end.x) - 0.3).abs() < 1e-9);
        // The phase advanced 2π per step.
        let steps = (states[n - 1].phase.value - states[0].phase.value) / TAU;
        assert!((steps - p.cadence_hz * 25.0).abs() < 1e-6, "{steps}");
    }
}
