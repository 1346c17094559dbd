//! Scenarios (SCENARIO.md §3, §4, §8) and their truth trajectory.
//!
//! A scenario is a list of rate *pulses*: over `[t_start, t_end)` a pulse adds constant
//! Euler-angle rates and a constant speed rate. Pulses are merged into knots with
//! piecewise-constant rates, so roll, pitch, yaw and speed are piecewise linear in time and
//! exact at every sample (SCENARIO.md §2). The one exception is the coordinated turn of S1,
//! where the yaw rate is `g·tanφ/V`; its yaw is integrated in closed form.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::rotation::{body_rate_from_euler_rates, Vec3};
use crate::SimError;

/// The scenarios of SCENARIO.md.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Scenario {
    /// Primary scenario (§3): 450 s at 100 Hz, nine "roll first, then heading change" turn
    /// blocks (starts 60, 95, …, 340 s; R,R,R,L,R,R,R,L,R), speed changes, pitch-down at 400 s.
    S2,
    /// Coordinated-turn variant (§4): as S2 but each block rolls to ±20° and the yaw rate is
    /// always `g·tanφ/V` (no lateral specific force).
    S1,
    /// Vehicle-like scenario (§8): 330 s at 200 Hz, stationary start and end, 90° turns at
    /// 15 °/s with outward body roll, two brakings at −3 m/s², band-limited vibration.
    Vehicle,
}

/// Initial heading of S1 and S2, deg (SCENARIO.md §3).
pub const S2_YAW0_DEG: f64 = 30.0;
/// Initial speed of S1 and S2, m/s.
pub const S2_SPEED0_M_S: f64 = 20.0;
/// Turn-block start times of S1 and S2, s.
pub const S2_TURN_STARTS_S: [f64; 9] =
    [60.0, 95.0, 130.0, 165.0, 200.0, 235.0, 270.0, 305.0, 340.0];
/// Turn directions of S1 and S2 (+1 right, −1 left): R,R,R,L,R,R,R,L,R.
pub const S2_TURN_DIRECTIONS: [f64; 9] = [1.0, 1.0, 1.0, -1.0, 1.0, 1.0, 1.0, -1.0, 1.0];
/// Initial heading of the vehicle scenario, deg (a free choice, \[C\] in SCENARIO.md; not a multiple of 90° so
/// that N/E mix-ups show).
pub const VEHICLE_YAW0_DEG: f64 = 60.0;
/// Cruise speed of the vehicle scenario, m/s.
pub const VEHICLE_CRUISE_M_S: f64 = 12.0;
/// Yaw rate of the vehicle turns, deg/s.
pub const VEHICLE_TURN_RATE_DEG_S: f64 = 15.0;
/// Body roll per lateral acceleration in the vehicle turns, deg per m/s² (outward).
pub const VEHICLE_ROLL_PER_LAT_ACC_DEG_PER_M_S2: f64 = 0.5;
/// Duration of the linear roll ramp into and out of a vehicle turn, s.
pub const VEHICLE_ROLL_RAMP_S: f64 = 0.5;

impl Scenario {
    /// All scenarios.
    pub const ALL: [Scenario; 3] = [Scenario::S2, Scenario::S1, Scenario::Vehicle];

    /// Length of the run, s (the last sample is at this time).
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        match self {
            Scenario::S2 | Scenario::S1 => 450.0,
            Scenario::Vehicle => 330.0,
        }
    }

    /// Default IMU (and truth) rate, Hz: 100 for S1/S2, 200 for the vehicle.
    #[must_use]
    pub fn default_imu_rate_hz(&self) -> f64 {
        match self {
            Scenario::S2 | Scenario::S1 => 100.0,
            Scenario::Vehicle => 200.0,
        }
    }

    /// Initial heading, deg.
    #[must_use]
    pub fn default_yaw0_deg(&self) -> f64 {
        match self {
            Scenario::S2 | Scenario::S1 => S2_YAW0_DEG,
            Scenario::Vehicle => VEHICLE_YAW0_DEG,
        }
    }

    /// The profile meant for this scenario: ADIS16488-like for the vehicle, consumer otherwise.
    #[must_use]
    pub fn default_profile(&self) -> crate::Profile {
        match self {
            Scenario::S2 | Scenario::S1 => crate::Profile::Consumer,
            Scenario::Vehicle => crate::Profile::Adis16488,
        }
    }

    /// The lower-case name accepted by [`FromStr`] (`"s2"`, `"s1"`, `"vehicle"`).
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Scenario::S2 => "s2",
            Scenario::S1 => "s1",
            Scenario::Vehicle => "vehicle",
        }
    }
}

impl fmt::Display for Scenario {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Scenario {
    type Err = SimError;

    /// Parses `"s2"`, `"s1"` or `"vehicle"` (also `"v"`), case-insensitively.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "s2" => Ok(Scenario::S2),
            "s1" => Ok(Scenario::S1),
            "vehicle" | "v" => Ok(Scenario::Vehicle),
            _ => Err(SimError::UnknownName {
                kind: "scenario",
                name: s.to_owned(),
                expected: "s2, s1, vehicle",
            }),
        }
    }
}

/// Round a time to the nanosecond so that knot times and sample times `k/rate`, both the
/// nearest doubles of short decimals, compare exactly (e.g. `60 + 8.9` vs `68.9`).
fn snap(t: f64) -> f64 {
    (t * 1e9).round() / 1e9
}

/// Constant rates over `[t_start, t_end)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Pulse {
    t_start: f64,
    t_end: f64,
    /// roll, pitch, yaw rates (rad/s) and speed rate (m/s²)
    rates: [f64; 4],
    /// yaw rate is `g·tanφ/V` (the yaw entry of `rates` is ignored)
    coordinated: bool,
}

impl Pulse {
    fn new(t_start: f64, t_end: f64, rates: [f64; 4]) -> Self {
        Pulse {
            t_start: snap(t_start),
            t_end: snap(t_end),
            rates,
            coordinated: false,
        }
    }
    fn roll(t0: f64, t1: f64, rate_deg_s: f64) -> Self {
        Self::new(t0, t1, [rate_deg_s.to_radians(), 0.0, 0.0, 0.0])
    }
    fn pitch(t0: f64, t1: f64, rate_deg_s: f64) -> Self {
        Self::new(t0, t1, [0.0, rate_deg_s.to_radians(), 0.0, 0.0])
    }
    fn yaw(t0: f64, t1: f64, rate_deg_s: f64) -> Self {
        Self::new(t0, t1, [0.0, 0.0, rate_deg_s.to_radians(), 0.0])
    }
    fn speed(t0: f64, t1: f64, rate_m_s2: f64) -> Self {
        Self::new(t0, t1, [0.0, 0.0, 0.0, rate_m_s2])
    }
    fn coordinated(mut self) -> Self {
        self.coordinated = true;
        self
    }
}

/// Start of an interval with constant rates.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Knot {
    t: f64,
    /// roll, pitch, yaw (unwrapped) in rad and speed in m/s at `t`
    state: [f64; 4],
    /// roll, pitch, yaw rates (rad/s; yaw ignored if coordinated) and speed rate (m/s²)
    rates: [f64; 4],
    coordinated: bool,
}

/// Kinematic truth at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Kinematics {
    pub roll_rad: f64,
    pub pitch_rad: f64,
    /// unwrapped
    pub yaw_rad: f64,
    pub speed_m_s: f64,
    pub euler_rate_rad_s: Vec3,
    pub speed_rate_m_s2: f64,
}

impl Kinematics {
    /// NED velocity `v^n = V [cθ cψ, cθ sψ, −sθ]` (SCENARIO.md §2).
    pub fn vel_ned(&self) -> Vec3 {
        let (st, ct) = self.pitch_rad.sin_cos();
        let (sp, cp) = self.yaw_rad.sin_cos();
        let v = self.speed_m_s;
        [v * ct * cp, v * ct * sp, -v * st]
    }

    /// NED kinematic acceleration (SCENARIO.md §2):
    /// `a^n = V̇ [cθ cψ, cθ sψ, −sθ] + V [−sθ θ̇ cψ − cθ sψ ψ̇, −sθ θ̇ sψ + cθ cψ ψ̇, −cθ θ̇]`.
    pub fn acc_ned(&self) -> Vec3 {
        let (st, ct) = self.pitch_rad.sin_cos();
        let (sp, cp) = self.yaw_rad.sin_cos();
        let v = self.speed_m_s;
        let dv = self.speed_rate_m_s2;
        let dth = self.euler_rate_rad_s[1];
        let dps = self.euler_rate_rad_s[2];
        [
            dv * ct * cp + v * (-st * dth * cp - ct * sp * dps),
            dv * ct * sp + v * (-st * dth * sp + ct * cp * dps),
            -dv * st + v * (-ct * dth),
        ]
    }

    /// Body rate (FRD, rad/s) from the Euler rates (SCENARIO.md §2).
    pub fn body_rate(&self) -> Vec3 {
        body_rate_from_euler_rates(self.roll_rad, self.pitch_rad, self.euler_rate_rad_s)
    }

    /// True if the body moves or is about to (speed > 0 or speed changing).
    pub fn moving(&self) -> bool {
        /// Below this speed (m/s) a vehicle with zero speed rate counts as stopped; it absorbs
        /// the round-off of accelerating and braking back to 0.
        const STOPPED_SPEED_M_S: f64 = 1e-6;
        self.speed_m_s.abs() > STOPPED_SPEED_M_S || self.speed_rate_m_s2 != 0.0
    }
}

/// Piecewise-constant-rate trajectory (attitude and speed).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Timeline {
    knots: Vec<Knot>,
    gravity_m_s2: f64,
}

/// Below this magnitude (rad/s) a roll rate counts as zero in the closed-form coordinated yaw.
const ZERO_ROLL_RATE_RAD_S: f64 = 1e-12;

impl Timeline {
    /// Merge `pulses` starting from `initial` = [roll, pitch, yaw (rad), speed (m/s)] at t = 0.
    /// Before t = 0 the initial state holds with zero rates.
    fn from_pulses(initial: [f64; 4], pulses: &[Pulse], gravity_m_s2: f64) -> Self {
        let mut times: Vec<f64> = vec![0.0];
        for p in pulses {
            times.push(p.t_start);
            times.push(p.t_end);
        }
        times.retain(|t| *t >= 0.0);
        times.sort_by(f64::total_cmp);
        times.dedup();
        let mut knots: Vec<Knot> = Vec::with_capacity(times.len());
        let mut state = initial;
        for &t in &times {
            let mut rates = [0.0; 4];
            let mut coordinated = false;
            for p in pulses.iter().filter(|p| p.t_start <= t && t < p.t_end) {
                for (r, pr) in rates.iter_mut().zip(p.rates.iter()) {
                    *r += pr;
                }
                coordinated |= p.coordinated;
            }
            if coordinated {
                rates[2] = 0.0;
            }
            if let Some(prev) = knots.last() {
                state = Self::propagate(prev, t, gravity_m_s2).state_vec();
            }
            knots.push(Knot {
                t,
                state,
                rates,
                coordinated,
            });
        }
        Timeline {
            knots,
            gravity_m_s2,
        }
    }

    /// State at `t` inside the interval that starts at knot `k`.
    fn propagate(k: &Knot, t: f64, g: f64) -> Kinematics {
        let tau = t - k.t;
        let roll = k.state[0] + k.rates[0] * tau;
        let pitch = k.state[1] + k.rates[1] * tau;
        let speed = k.state[3] + k.rates[3] * tau;
        let (yaw, yaw_rate) = if k.coordinated {
            // ψ̇ = g tanφ / V with V constant over the interval (S1 turns) and φ linear:
            // ψ(τ) = ψ0 + (g/V) ∫ tan(φ0 + p s) ds = ψ0 + (g/V) ln(cos φ0 / cos φ(τ)) / p
            let v = k.state[3];
            let p = k.rates[0];
            let dyaw = if p.abs() < ZERO_ROLL_RATE_RAD_S {
                g / v * k.state[0].tan() * tau
            } else {
                g / v * (k.state[0].cos() / roll.cos()).ln() / p
            };
            (k.state[2] + dyaw, g * roll.tan() / v)
        } else {
            (k.state[2] + k.rates[2] * tau, k.rates[2])
        };
        Kinematics {
            roll_rad: roll,
            pitch_rad: pitch,
            yaw_rad: yaw,
            speed_m_s: speed,
            euler_rate_rad_s: [k.rates[0], k.rates[1], yaw_rate],
            speed_rate_m_s2: k.rates[3],
        }
    }

    /// Kinematic truth at time `t` (s). A knot's rates apply from its time on (a segment
    /// includes its start and excludes its end); before t = 0 the initial state holds.
    pub fn at(&self, t: f64) -> Kinematics {
        let idx = self.knots.partition_point(|k| k.t <= t);
        match idx.checked_sub(1).and_then(|i| self.knots.get(i)) {
            Some(k) => Self::propagate(k, t, self.gravity_m_s2),
            None => {
                // before the first knot: hold the initial state, zero rates
                let s = self.knots.first().map_or([0.0; 4], |k| k.state);
                Kinematics {
                    roll_rad: s[0],
                    pitch_rad: s[1],
                    yaw_rad: s[2],
                    speed_m_s: s[3],
                    euler_rate_rad_s: [0.0; 3],
                    speed_rate_m_s2: 0.0,
                }
            }
        }
    }
}

impl Kinematics {
    fn state_vec(&self) -> [f64; 4] {
        [self.roll_rad, self.pitch_rad, self.yaw_rad, self.speed_m_s]
    }
}

/// S2 turn block (SCENARIO.md §3) starting at `ts` with direction `d` (+1 right, −1 left).
fn s2_turn_block(ts: f64, d: f64) -> [Pulse; 3] {
    [
        Pulse::roll(ts, ts + 3.0, d * 5.0),
        Pulse::yaw(ts + 4.0, ts + 14.0, d * 9.0),
        Pulse::roll(ts + 15.0, ts + 18.0, -d * 5.0),
    ]
}

/// S1 turn block (SCENARIO.md §4): roll-in 4 s at d·5 °/s, hold 4.9 s, roll-out 4 s, the yaw
/// rate always `g·tanφ/V`.
fn s1_turn_block(ts: f64, d: f64) -> [Pulse; 3] {
    [
        Pulse::roll(ts, ts + 4.0, d * 5.0).coordinated(),
        Pulse::roll(ts + 4.0, ts + 8.9, 0.0).coordinated(),
        Pulse::roll(ts + 8.9, ts + 12.9, -d * 5.0).coordinated(),
    ]
}

/// The segments of S1/S2 that are not turn blocks (SCENARIO.md §3 table).
fn s2_common_pulses() -> Vec<Pulse> {
    vec![
        Pulse::speed(115.0, 120.0, 1.0),
        Pulse::speed(123.0, 128.0, -1.0),
        Pulse::speed(255.0, 259.0, 1.5),
        Pulse::speed(262.0, 266.0, -1.5),
        Pulse::pitch(400.0, 402.5, -2.0),
    ]
}

/// Vehicle straights (s) between turns, after the initial 10 s stop and 6 s acceleration.
/// Ten straights of 20–30 s and nine 6 s turns fill 16…316 s; braking to a stop at 316–320 s.
const VEHICLE_STRAIGHTS_S: [f64; 10] = [25.0, 22.0, 30.0, 24.0, 20.0, 28.0, 26.0, 21.0, 27.0, 23.0];
/// Vehicle turn directions (+1 right, −1 left).
const VEHICLE_TURN_DIRECTIONS: [f64; 9] = [1.0, -1.0, 1.0, 1.0, -1.0, 1.0, -1.0, -1.0, 1.0];

/// The vehicle scenario (SCENARIO.md §8; the free choices are documented inline).
fn vehicle_pulses() -> Vec<Pulse> {
    let mut p = vec![
        // 0–10 s stationary; 10–16 s accelerate at 2 m/s² to 12 m/s
        Pulse::speed(10.0, 16.0, 2.0),
        // first braking inside straight 3 (75–105 s): 12 → 6 m/s at −3 m/s², 8 s at 6 m/s,
        // back to 12 m/s at +2 m/s²
        Pulse::speed(80.0, 82.0, -3.0),
        Pulse::speed(90.0, 93.0, 2.0),
        // a gentle hill inside straight 7 (201–227 s): pitch 0 → +2° → −2° → 0 at 0.5 °/s
        Pulse::pitch(205.0, 209.0, 0.5),
        Pulse::pitch(213.0, 221.0, -0.5),
        Pulse::pitch(222.0, 226.0, 0.5),
        // final braking 316–320 s: 12 → 0 m/s at −3 m/s², then stationary to 330 s
        Pulse::speed(316.0, 320.0, -3.0),
    ];
    let turn_s = 90.0 / VEHICLE_TURN_RATE_DEG_S;
    let lat_acc = VEHICLE_CRUISE_M_S * VEHICLE_TURN_RATE_DEG_S.to_radians();
    let roll_deg = VEHICLE_ROLL_PER_LAT_ACC_DEG_PER_M_S2 * lat_acc;
    let mut t = 16.0;
    for (i, straight) in VEHICLE_STRAIGHTS_S.iter().enumerate() {
        t += straight;
        if let Some(&d) = VEHICLE_TURN_DIRECTIONS.get(i) {
            // 90° at d·15 °/s; the body rolls outward (−d) by 0.5°/(m/s²)·V·ψ̇, ramped
            // linearly over 0.5 s from the start of the turn and back from its end
            // (the suspension lags the lateral acceleration).
            let ramp = -d * roll_deg / VEHICLE_ROLL_RAMP_S;
            p.push(Pulse::yaw(t, t + turn_s, d * VEHICLE_TURN_RATE_DEG_S));
            p.push(Pulse::roll(t, t + VEHICLE_ROLL_RAMP_S, ramp));
            p.push(Pulse::roll(
                t + turn_s,
                t + turn_s + VEHICLE_ROLL_RAMP_S,
                -ramp,
            ));
            t += turn_s;
        }
    }
    p
}

/// Build the truth timeline of `scenario` with initial heading `yaw0_deg` and gravity `g`.
pub(crate) fn timeline(scenario: Scenario, yaw0_deg: f64, gravity_m_s2: f64) -> Timeline {
    let yaw0 = yaw0_deg.to_radians();
    match scenario {
        Scenario::S2 => {
            let mut p = s2_common_pulses();
            for (&ts, &d) in S2_TURN_STARTS_S.iter().zip(S2_TURN_DIRECTIONS.iter()) {
                p.extend(s2_turn_block(ts, d));
            }
            Timeline::from_pulses([0.0, 0.0, yaw0, S2_SPEED0_M_S], &p, gravity_m_s2)
        }
        Scenario::S1 => {
            let mut p = s2_common_pulses();
            for (&ts, &d) in S2_TURN_STARTS_S.iter().zip(S2_TURN_DIRECTIONS.iter()) {
                p.extend(s1_turn_block(ts, d));
            }
            Timeline::from_pulses([0.0, 0.0, yaw0, S2_SPEED0_M_S], &p, gravity_m_s2)
        }
        Scenario::Vehicle => {
            Timeline::from_pulses([0.0, 0.0, yaw0, 0.0], &vehicle_pulses(), gravity_m_s2)
        }
    }
}

/// Heading change of one S1 turn block, rad, in closed form (≈ 90° for g = 9.80665):
/// `(g/V)·(2·(−ln cos 20°)/(5 °/s) + tan 20°·4.9 s)`.
#[must_use]
pub fn s1_block_heading_change_rad(gravity_m_s2: f64) -> f64 {
    let a = 5f64.to_radians();
    let phi = 20f64.to_radians();
    let gv = gravity_m_s2 / S2_SPEED0_M_S;
    gv * (2.0 * (-phi.cos().ln()) / a + phi.tan() * 4.9)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Accumulated round-off of summing a few dozen rate×duration products, rad or m/s.
    const ACCUM_TOL: f64 = 1e-9;

    #[test]
    fn names_round_trip() {
        for s in Scenario::ALL {
            assert_eq!(s.to_string().parse::<Scenario>().ok(), Some(s));
        }
        assert!("s3".parse::<Scenario>().is_err());
    }

    #[test]
    fn segment_includes_start_excludes_end() {
        let tl = timeline(Scenario::S2, 30.0, 9.80665);
        assert_eq!(tl.at(59.99).euler_rate_rad_s[0], 0.0);
        assert!((tl.at(60.0).euler_rate_rad_s[0] - 5f64.to_radians()).abs() < ACCUM_TOL);
        assert_eq!(tl.at(63.0).euler_rate_rad_s[0], 0.0);
        // S1's 68.9 s knot equals the sample time 6890/100 exactly
        let s1 = timeline(Scenario::S1, 30.0, 9.80665);
        let k = 6890.0 / 100.0;
        assert!(s1.at(k).euler_rate_rad_s[0] < 0.0);
        assert_eq!(s1.at(k - 1e-9).euler_rate_rad_s[0], 0.0);
    }

    #[test]
    fn acc_ned_is_derivative_of_vel_ned() {
        // Central difference with h = 1e-5 s: truncation ~h²·V·|rate|³, round-off ~1e-16·V/h.
        const DIFF_TOL_M_S2: f64 = 1e-7;
        let h = 1e-5;
        let base = Kinematics {
            roll_rad: 0.2,
            pitch_rad: -0.3,
            yaw_rad: 2.0,
            speed_m_s: 17.0,
            euler_rate_rad_s: [0.1, 0.15, -0.2],
            speed_rate_m_s2: 1.3,
        };
        let at = |s: f64| Kinematics {
            roll_rad: base.roll_rad + base.euler_rate_rad_s[0] * s,
            pitch_rad: base.pitch_rad + base.euler_rate_rad_s[1] * s,
            yaw_rad: base.yaw_rad + base.euler_rate_rad_s[2] * s,
            speed_m_s: base.speed_m_s + base.speed_rate_m_s2 * s,
            ..base
        };
        let (vp, vm) = (at(h).vel_ned(), at(-h).vel_ned());
        let a = base.acc_ned();
        for i in 0..3 {
            assert!(
                ((vp[i] - vm[i]) / (2.0 * h) - a[i]).abs() < DIFF_TOL_M_S2,
                "axis {i}"
            );
        }
    }

    #[test]
    fn s1_block_turns_about_90_deg() {
        let g = 9.80665;
        let tl = timeline(Scenario::S1, 30.0, g);
        let d = tl.at(72.9).yaw_rad - tl.at(60.0).yaw_rad;
        assert!((d - s1_block_heading_change_rad(g)).abs() < ACCUM_TOL);
        assert!((d.to_degrees() - 90.0).abs() < 1.0);
    }

    #[test]
    fn vehicle_turns_happen_at_cruise_speed() {
        let tl = timeline(Scenario::Vehicle, 0.0, 9.80665);
        let mut t = 0.0;
        while t < 330.0 {
            let k = tl.at(t);
            if k.euler_rate_rad_s[2] != 0.0 {
                assert!(
                    (k.speed_m_s - VEHICLE_CRUISE_M_S).abs() < ACCUM_TOL,
                    "t={t}"
                );
            }
            t += 0.05;
        }
    }
}
