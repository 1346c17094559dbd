//! Scenarios (SCENARIO.md §3, §4, §8) and their truth trajectory.
//!
//! A scenario is a list of rate *pulses*: over `[t_start, t_end)` a pulse adds constant
//! Euler-angle rates and a constant speed rate. Pulses are merged into knots with
//! piecewise-constant rates, so roll, pitch, yaw and speed are piecewise linear in time and
//! exact at every sample (SCENARIO.md §2). The one exception is the coordinated turn of S1,
//! where the yaw rate is `g·tanφ/V`; its yaw is integrated in closed form.
//!
//! The road scenario uses the same pulse model. The ship and the fault scenarios use the
//! smooth analytic trajectories of the private `motion` module (sums of sinusoids;
//! rotations about fixed body axes). Every scenario's motion is behind the private `Motion`.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use rand::Rng;

use crate::motion::{RotMotion, RotProfile, RotSegment, ShipMotion, Sine, State};
use crate::rotation::{body_rate_from_euler_rates, dcm_from_euler, quat_from_euler, Vec3};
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
    /// Ship (`ship`): 1800 s at 100 Hz of wave motion. Roll and pitch are sums of five
    /// sinusoids over 0.07–0.4 Hz (roll peak ≈ ±9°, pitch ≈ ±5.5°), heave ±1.75 m,
    /// surge and sway up to ≈ 2 m/s² (zero-mean), heading wandering by ±35° around its
    /// initial value at 2–6 mHz, forward speed 0.5–1.5 m/s (so the GNSS course is mostly
    /// noise). Frequencies, phases, amplitudes, speed and the turn-on gyro bias
    /// (0.3–0.5 °/s on x and y, random signs, |z| ≤ 0.3 °/s) are drawn per seed.
    Ship,
    /// Road car (`road`): 600 s at 100 Hz, 5–25 m/s with three stops, hills of ±3–5° grade,
    /// corners with lateral acceleration 2–4 m/s² and outward body roll 0.5°/(m/s²),
    /// vibration 10–40 Hz of 2 m/s² RMS while moving.
    Road,
    /// Fault `shock`: 60 s at rest at roll 5°, pitch −3°; at 20–20.5 s a burst of saturated
    /// samples (gyro uniform in ±1.25 × range, clipped at the range; accelerometer the same
    /// with the accelerometer range). The truth stays the rest attitude.
    Shock,
    /// Fault `gap-turn`: 80 s; at rest level, then a logging gap 20–40 s (no IMU or truth
    /// rows) during which the unit turns to roll 60°, pitch −30°, yaw +45°; then at rest.
    GapTurn,
    /// Fault `spin-start`: 60 s; the log starts while the unit spins at 2 rev/s about a
    /// tilted body axis (`[0.3, 0, 1]` normalised), 1 s at that rate, then a raised-cosine
    /// deceleration to rest at 5.25 s; at rest afterwards.
    SpinStart,
    /// Fault `tumble`: 60 s; rest until 5 s, then eleven rotations (full turns about x, y, z
    /// and combined axes, a rest near pitch +90°, passes through pitch ±90°, peak rates
    /// 270–360 °/s) with 2–3 s rests between, each with a small out-and-back translation
    /// (≤ 0.45 m/s²);
    /// motion ends at 49 s, rest to 60 s.
    Tumble,
    /// Aerobatic flight (`aerobatic`): 240 s at 100 Hz of an aircraft flying at a constant
    /// 20 m/s along its body x axis (no sideslip or angle of attack; `crab_deg` adds a
    /// wind, as on S1/S2): 30 s straight and level, then banked turns, two loops, dives
    /// to pitch −75° held for 2 s (one with a half roll there), an axial roll and a
    /// climb to +60°, each a rotation about a fixed body axis from rest rate to rest
    /// rate, with straight flight between them. Peak rates 50–180 °/s, accelerations up
    /// to 2.6 g: the manoeuvres of `apm-plane-testlog2`'s flight with an exact truth.
    Aerobatic,
}

/// A fault window of a scenario (written to `meta.json` as `fault`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fault {
    /// `"shock"`, `"gap"`, `"spin"` or `"tumble"`.
    pub kind: &'static str,
    /// Start of the fault, s.
    pub start_s: f64,
    /// End of the fault, s: recovery is measured from here.
    pub end_s: f64,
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

/// Shock burst of the `shock` scenario, s (`[start, end)`).
pub const SHOCK_BURST_S: (f64, f64) = (20.0, 20.5);
/// Logging gap of the `gap-turn` scenario, s (`[start, end)`: no IMU rows).
pub const GAP_TURN_GAP_S: (f64, f64) = (20.0, 40.0);
/// Spin rate at the start of `spin-start`, rev/s.
pub const SPIN_START_REV_S: f64 = 2.0;
/// End of the deceleration of `spin-start`, s.
pub const SPIN_START_END_S: f64 = 5.25;
/// The fault burst draws values uniformly in ± this factor × the range, then clips.
pub const SHOCK_OVERRANGE_FACTOR: f64 = 1.25;

impl Scenario {
    /// All scenarios.
    pub const ALL: [Scenario; 10] = [
        Scenario::S2,
        Scenario::S1,
        Scenario::Vehicle,
        Scenario::Ship,
        Scenario::Road,
        Scenario::Shock,
        Scenario::GapTurn,
        Scenario::SpinStart,
        Scenario::Tumble,
        Scenario::Aerobatic,
    ];
    /// The scenarios of SCENARIO.md (S2, S1, vehicle).
    pub const PAPER: [Scenario; 3] = [Scenario::S2, Scenario::S1, Scenario::Vehicle];
    /// The fault scenarios (each with a [`Scenario::fault`] window).
    pub const FAULTS: [Scenario; 4] = [
        Scenario::Shock,
        Scenario::GapTurn,
        Scenario::SpinStart,
        Scenario::Tumble,
    ];
    /// Accepted names, for messages.
    pub const NAMES: &'static str =
        "s2, s1, vehicle, ship, road, shock, gap-turn, spin-start, tumble, aerobatic";

    /// Length of the run, s (the last sample is at this time).
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        match self {
            Scenario::S2 | Scenario::S1 => 450.0,
            Scenario::Vehicle => 330.0,
            Scenario::Ship => 1800.0,
            Scenario::Road => 600.0,
            Scenario::Shock | Scenario::SpinStart | Scenario::Tumble => 60.0,
            Scenario::GapTurn => 80.0,
            Scenario::Aerobatic => 240.0,
        }
    }

    /// Default IMU (and truth) rate, Hz: 200 for the vehicle, 100 otherwise.
    #[must_use]
    pub fn default_imu_rate_hz(&self) -> f64 {
        match self {
            Scenario::Vehicle => 200.0,
            _ => 100.0,
        }
    }

    /// Default GNSS rate, Hz: 5, none (0) for the fault scenarios.
    #[must_use]
    pub fn default_gnss_rate_hz(&self) -> f64 {
        if self.fault().is_some() {
            0.0
        } else {
            crate::gnss::GNSS_RATE_HZ
        }
    }

    /// Initial heading, deg.
    #[must_use]
    pub fn default_yaw0_deg(&self) -> f64 {
        match self {
            Scenario::S2 | Scenario::S1 => S2_YAW0_DEG,
            Scenario::Vehicle => VEHICLE_YAW0_DEG,
            Scenario::Ship => 45.0,
            Scenario::Road => 120.0,
            Scenario::Shock => 20.0,
            Scenario::GapTurn => 10.0,
            Scenario::SpinStart => -40.0,
            Scenario::Tumble => 30.0,
            Scenario::Aerobatic => 60.0,
        }
    }

    /// The profile meant for this scenario: ADIS16488-like for the vehicle, consumer otherwise.
    #[must_use]
    pub fn default_profile(&self) -> crate::Profile {
        match self {
            Scenario::Vehicle => crate::Profile::Adis16488,
            _ => crate::Profile::Consumer,
        }
    }

    /// True for the air scenarios (S1, S2, aerobatic), where `crab_deg` means wind; on the
    /// others it means a mount yaw of the IMU.
    #[must_use]
    pub fn is_air(&self) -> bool {
        matches!(self, Scenario::S2 | Scenario::S1 | Scenario::Aerobatic)
    }

    /// True where the gyro outputs the mean rate over each sample interval, as a digital
    /// MEMS gyro does (its decimation filter averages the rate between output samples):
    /// the scenarios added for held-out motion and faults (ship, road, shock, gap-turn,
    /// spin-start, tumble, aerobatic). S2, S1 and the vehicle scenario keep SCENARIO.md's
    /// instantaneous samples.
    #[must_use]
    pub fn gyro_interval_mean(&self) -> bool {
        !matches!(self, Scenario::S2 | Scenario::S1 | Scenario::Vehicle)
    }

    /// The fault window of a fault scenario, `None` for the others.
    #[must_use]
    pub fn fault(&self) -> Option<Fault> {
        let (kind, start_s, end_s) = match self {
            Scenario::Shock => ("shock", SHOCK_BURST_S.0, SHOCK_BURST_S.1),
            Scenario::GapTurn => ("gap", GAP_TURN_GAP_S.0, GAP_TURN_GAP_S.1),
            Scenario::SpinStart => ("spin", 0.0, SPIN_START_END_S),
            Scenario::Tumble => ("tumble", TUMBLE_START_S, TUMBLE_END_S),
            _ => return None,
        };
        Some(Fault {
            kind,
            start_s,
            end_s,
        })
    }

    /// IMU rows are missing over `[start, end)` (the `gap-turn` logging gap).
    #[must_use]
    pub fn imu_gap_s(&self) -> Option<(f64, f64)> {
        matches!(self, Scenario::GapTurn).then_some(GAP_TURN_GAP_S)
    }

    /// The IMU outputs saturated random values over `[start, end)` (the `shock` burst).
    #[must_use]
    pub fn shock_burst_s(&self) -> Option<(f64, f64)> {
        matches!(self, Scenario::Shock).then_some(SHOCK_BURST_S)
    }

    /// The lower-case name accepted by [`FromStr`] (`"s2"`, `"s1"`, `"vehicle"`, `"ship"`,
    /// `"road"`, `"shock"`, `"gap-turn"`, `"spin-start"`, `"tumble"`, `"aerobatic"`).
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Scenario::S2 => "s2",
            Scenario::S1 => "s1",
            Scenario::Vehicle => "vehicle",
            Scenario::Ship => "ship",
            Scenario::Road => "road",
            Scenario::Shock => "shock",
            Scenario::GapTurn => "gap-turn",
            Scenario::SpinStart => "spin-start",
            Scenario::Tumble => "tumble",
            Scenario::Aerobatic => "aerobatic",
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

    /// Parses a [`Scenario::name`] (also `"v"` for the vehicle, `_` for `-`),
    /// case-insensitively.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().replace('_', "-").as_str() {
            "s2" => Ok(Scenario::S2),
            "s1" => Ok(Scenario::S1),
            "vehicle" | "v" => Ok(Scenario::Vehicle),
            "ship" => Ok(Scenario::Ship),
            "road" => Ok(Scenario::Road),
            "shock" => Ok(Scenario::Shock),
            "gap-turn" => Ok(Scenario::GapTurn),
            "spin-start" => Ok(Scenario::SpinStart),
            "tumble" => Ok(Scenario::Tumble),
            "aerobatic" => Ok(Scenario::Aerobatic),
            _ => Err(SimError::UnknownName {
                kind: "scenario",
                name: s.to_owned(),
                expected: Scenario::NAMES,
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
        Scenario::Road => {
            Timeline::from_pulses([0.0, 0.0, yaw0, 0.0], &road_pulses(), gravity_m_s2)
        }
        // not pulse scenarios (see `motion`): a level stationary timeline
        _ => Timeline::from_pulses([0.0, 0.0, yaw0, 0.0], &[], gravity_m_s2),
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

/// Body roll per lateral acceleration in the road corners, deg per m/s² (outward).
pub const ROAD_ROLL_PER_LAT_ACC_DEG_PER_M_S2: f64 = 0.5;
/// Rate of the road grade changes, deg/s.
pub const ROAD_GRADE_RATE_DEG_S: f64 = 1.0;

/// Builds the road timeline step by step, keeping the time and speed.
struct RoadBuilder {
    t: f64,
    v: f64,
    pulses: Vec<Pulse>,
}

impl RoadBuilder {
    fn wait(&mut self, dur: f64) {
        self.t += dur;
    }
    /// Constant acceleration `acc` (sign chosen from the target) to speed `v`.
    fn speed_to(&mut self, v: f64, acc: f64) {
        let a = acc.abs() * (v - self.v).signum();
        let dur = (v - self.v) / a;
        self.pulses.push(Pulse::speed(self.t, self.t + dur, a));
        self.t += dur;
        self.v = v;
    }
    /// A corner of `angle_deg` (sign = direction, + right) at lateral acceleration
    /// `lat_m_s2`: yaw rate `lat/V`, body roll outward `0.5°/(m/s²)·lat` ramped over 0.5 s.
    fn corner(&mut self, angle_deg: f64, lat_m_s2: f64) {
        let d = angle_deg.signum();
        let rate_deg_s = (lat_m_s2 / self.v).to_degrees();
        let dur = angle_deg.abs() / rate_deg_s;
        let roll_deg = ROAD_ROLL_PER_LAT_ACC_DEG_PER_M_S2 * lat_m_s2;
        let ramp = -d * roll_deg / VEHICLE_ROLL_RAMP_S;
        let t = self.t;
        self.pulses.push(Pulse::yaw(t, t + dur, d * rate_deg_s));
        self.pulses
            .push(Pulse::roll(t, t + VEHICLE_ROLL_RAMP_S, ramp));
        self.pulses
            .push(Pulse::roll(t + dur, t + dur + VEHICLE_ROLL_RAMP_S, -ramp));
        // half a second straight after the corner while the roll settles
        self.t += dur + VEHICLE_ROLL_RAMP_S;
    }
    /// A hill at constant speed: grade 0 → +g (hold) → −g (hold) → 0 at 1 °/s.
    fn hill(&mut self, grade_deg: f64, hold_s: f64) {
        let r = ROAD_GRADE_RATE_DEG_S;
        let up = grade_deg / r;
        let t = self.t;
        self.pulses.push(Pulse::pitch(t, t + up, r));
        let t = t + up + hold_s;
        self.pulses.push(Pulse::pitch(t, t + 2.0 * up, -r));
        let t = t + 2.0 * up + hold_s;
        self.pulses.push(Pulse::pitch(t, t + up, r));
        self.t = t + up;
    }
}

/// The road scenario (600 s): stops at the start, twice in between and at the end;
/// 5–25 m/s; hills of 3–5°; corners of 2–4 m/s² lateral acceleration.
fn road_pulses() -> Vec<Pulse> {
    let mut b = RoadBuilder {
        t: 0.0,
        v: 0.0,
        pulses: Vec::new(),
    };
    b.wait(10.0);
    b.speed_to(15.0, 2.0);
    b.wait(20.0);
    b.hill(4.0, 10.0);
    b.corner(90.0, 3.0);
    b.wait(15.0);
    b.speed_to(25.0, 1.5);
    b.wait(30.0);
    b.hill(3.0, 12.0);
    b.corner(-60.0, 4.0);
    b.wait(20.0);
    b.speed_to(0.0, 3.0);
    b.wait(15.0);
    b.speed_to(10.0, 2.5);
    b.corner(90.0, 4.0);
    b.wait(10.0);
    b.speed_to(20.0, 2.0);
    b.hill(5.0, 8.0);
    b.corner(-120.0, 3.5);
    b.wait(25.0);
    b.speed_to(5.0, 2.5);
    b.corner(90.0, 2.0);
    b.speed_to(18.0, 2.0);
    b.wait(30.0);
    b.corner(-30.0, 3.0);
    b.wait(3.0);
    b.corner(60.0, 3.0);
    b.wait(3.0);
    b.corner(-30.0, 3.0);
    b.wait(10.0);
    b.hill(3.0, 15.0);
    b.corner(150.0, 4.0);
    b.wait(20.0);
    b.speed_to(0.0, 3.0);
    b.wait(10.0);
    b.speed_to(22.0, 2.2);
    b.wait(20.0);
    b.corner(-90.0, 3.0);
    // cruise, then brake to a stop 10 s before the end
    let brake = 22.0 / 3.0;
    let end = Scenario::Road.duration_s() - 10.0 - brake;
    b.wait((end - b.t).max(0.0));
    b.speed_to(0.0, 3.0);
    b.pulses
}

/// Start of the tumble motion, s.
pub const TUMBLE_START_S: f64 = 5.0;
/// End of the tumble motion, s.
pub const TUMBLE_END_S: f64 = 49.0;

/// The rotation segments of `tumble`: (start s, length s, body axis, angle deg).
const TUMBLE_SEGMENTS: [(f64, f64, [f64; 3], f64); 11] = [
    (5.0, 2.0, [1.0, 0.0, 0.0], 360.0),
    (9.0, 2.0, [0.0, 1.0, 0.0], 360.0),
    (13.0, 2.0, [0.0, 0.0, 1.0], -360.0),
    (17.0, 2.0, [1.0, 1.0, 0.0], 360.0),
    (21.0, 2.0, [1.0, -1.0, 1.0], -360.0),
    // up to pitch ≈ +88°, rest 3 s there, then a roll turn there
    (25.0, 1.5, [0.0, 1.0, 0.0], 90.0),
    (29.5, 1.5, [1.0, 0.0, 0.0], 180.0),
    // down through pitch −90°
    (33.0, 2.0, [0.0, 1.0, 0.0], -180.0),
    (37.0, 2.0, [0.0, 1.0, 1.0], 270.0),
    (41.0, 2.0, [1.0, 0.0, -1.0], 360.0),
    (45.0, 4.0, [0.0, 0.0, 1.0], 720.0),
];

/// Airspeed of the `aerobatic` scenario, m/s (constant, along the body x axis).
pub const AEROBATIC_SPEED_M_S: f64 = 20.0;

/// The manoeuvres of `aerobatic`: (start s, length s, body axis, angle deg), each rest
/// rate to rest rate (`RotProfile::Smooth`, peak rate twice the mean).
const AEROBATIC_SEGMENTS: [(f64, f64, [f64; 3], f64); 22] = [
    // banked turn right: roll to 45°, 90° about the (now tilted) body axis that is the
    // vertical, roll back
    (30.0, 2.0, [1.0, 0.0, 0.0], 45.0),
    (32.0, 8.0, [0.0, 1.0, 1.0], 90.0),
    (40.0, 2.0, [1.0, 0.0, 0.0], -45.0),
    // inside loop
    (50.0, 10.0, [0.0, 1.0, 0.0], 360.0),
    // dive to pitch −75°, held 2 s, pull out
    (66.0, 3.0, [0.0, 1.0, 0.0], -75.0),
    (71.0, 3.0, [0.0, 1.0, 0.0], 75.0),
    // axial roll
    (80.0, 4.0, [1.0, 0.0, 0.0], 360.0),
    // banked turn left, 180°, bank 60°
    (90.0, 2.0, [1.0, 0.0, 0.0], -60.0),
    (92.0, 10.0, [0.0, -0.866_025_403_784_438_6, 0.5], -180.0),
    (102.0, 2.0, [1.0, 0.0, 0.0], 60.0),
    // dive to −75° with a half roll and back there, pull out
    (112.0, 3.0, [0.0, 1.0, 0.0], -75.0),
    (115.0, 2.0, [1.0, 0.0, 0.0], 180.0),
    (117.0, 2.0, [1.0, 0.0, 0.0], -180.0),
    (119.0, 3.0, [0.0, 1.0, 0.0], 75.0),
    // second loop, slower
    (130.0, 14.0, [0.0, 1.0, 0.0], 360.0),
    // climb to +60° and back
    (152.0, 3.0, [0.0, 1.0, 0.0], 60.0),
    (157.0, 3.0, [0.0, 1.0, 0.0], -60.0),
    // banked turn right, 270°, bank 30°
    (168.0, 2.0, [1.0, 0.0, 0.0], 30.0),
    (170.0, 20.0, [0.0, 0.5, 0.866_025_403_784_438_6], 270.0),
    (190.0, 2.0, [1.0, 0.0, 0.0], -30.0),
    // a last dive to −60°, pull out, then straight to the end
    (200.0, 3.0, [0.0, 1.0, 0.0], -60.0),
    (205.0, 3.0, [0.0, 1.0, 0.0], 60.0),
];

/// Quaternion `[w, x, y, z]` and rotation of the body from `from` to `to` (both body→NED):
/// returns the body-frame unit axis and angle (rad) of `from⁻¹ ⊗ to`.
fn relative_axis_angle(from: [f64; 4], to: [f64; 4]) -> (Vec3, f64) {
    let inv = [from[0], -from[1], -from[2], -from[3]];
    let mut d = crate::motion::quat_mul(inv, to);
    if d[0] < 0.0 {
        d = d.map(|x| -x);
    }
    let s = (d[1] * d[1] + d[2] * d[2] + d[3] * d[3]).sqrt();
    let angle = 2.0 * s.atan2(d[0]);
    (crate::motion::unit([d[1], d[2], d[3]]), angle)
}

/// The trajectory of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Motion {
    /// Euler-rate pulses (S2, S1, vehicle, road).
    Euler(Timeline),
    /// Ship wave motion.
    Ship(ShipMotion),
    /// Rotations about body axes (fault scenarios).
    Rot(RotMotion),
}

impl Motion {
    /// The kinematic truth at `t` (s).
    pub fn at(&self, t: f64) -> State {
        match self {
            Motion::Euler(tl) => {
                let k = tl.at(t);
                State {
                    c: dcm_from_euler(k.roll_rad, k.pitch_rad, k.yaw_rad),
                    q: quat_from_euler(k.roll_rad, k.pitch_rad, k.yaw_rad),
                    roll_rad: k.roll_rad,
                    pitch_rad: k.pitch_rad,
                    yaw_rad: k.yaw_rad,
                    euler_rate_rad_s: k.euler_rate_rad_s,
                    w_body_rad_s: k.body_rate(),
                    acc_ned_m_s2: k.acc_ned(),
                    vel_ned_m_s: k.vel_ned(),
                    speed_m_s: k.speed_m_s,
                    moving: k.moving(),
                }
            }
            Motion::Ship(m) => m.at(t),
            Motion::Rot(m) => m.at(t),
        }
    }

    /// NED velocity at `t` (the position integrand), m/s.
    pub fn vel_ned(&self, t: f64) -> Vec3 {
        match self {
            Motion::Euler(tl) => tl.at(t).vel_ned(),
            Motion::Ship(m) => m.at(t).vel_ned_m_s,
            Motion::Rot(m) => m.at(t).vel_ned_m_s,
        }
    }

    /// Analytic NED position where the motion has one (rotation scenarios), m.
    pub fn analytic_pos_ned(&self, t: f64) -> Option<Vec3> {
        match self {
            Motion::Rot(m) if !m.is_flying() => Some(m.pos_ned(t)),
            _ => None,
        }
    }
}

/// Uniform draw in `[a, b)`.
fn uniform<R: Rng>(rng: &mut R, a: f64, b: f64) -> f64 {
    a + (b - a) * rng.gen::<f64>()
}

/// A random sign.
fn sign<R: Rng>(rng: &mut R) -> f64 {
    if rng.gen::<bool>() {
        1.0
    } else {
        -1.0
    }
}

/// Sum of sinusoids with nominal (amplitude, frequency Hz) pairs, each amplitude scaled by
/// U(0.9, 1.1), each frequency by U(0.9, 1.1), phases U(0, 2π).
fn random_sines<R: Rng>(rng: &mut R, nominal: &[(f64, f64)]) -> Vec<Sine> {
    nominal
        .iter()
        .map(|&(a, f)| {
            let amp = a * uniform(rng, 0.9, 1.1);
            let f_hz = f * uniform(rng, 0.9, 1.1);
            Sine::new(amp, f_hz, uniform(rng, 0.0, std::f64::consts::TAU))
        })
        .collect()
}

/// Ship roll components: (amplitude deg, frequency Hz).
const SHIP_ROLL: [(f64, f64); 5] = [
    (4.5, 0.07),
    (2.5, 0.11),
    (1.2, 0.17),
    (0.6, 0.26),
    (0.3, 0.4),
];
/// Ship pitch components: (amplitude deg, frequency Hz).
const SHIP_PITCH: [(f64, f64); 5] = [
    (2.5, 0.09),
    (1.5, 0.13),
    (0.8, 0.2),
    (0.4, 0.3),
    (0.2, 0.45),
];
/// Ship heading wander: (amplitude deg, frequency Hz); the last two are wave yaw.
const SHIP_YAW: [(f64, f64); 4] = [(22.0, 0.0023), (10.0, 0.006), (2.0, 0.05), (1.0, 0.12)];
/// Ship heave (down): (amplitude m, frequency Hz).
const SHIP_HEAVE: [(f64, f64); 3] = [(1.0, 0.09), (0.5, 0.14), (0.25, 0.22)];
/// Ship surge/sway (north and east): (amplitude m, frequency Hz).
const SHIP_SURGE: [(f64, f64); 3] = [(0.8, 0.1), (0.4, 0.25), (0.15, 0.4)];

/// The ship's motion for `seed` (stream [`crate::RNG_STREAM_SCENARIO`]).
fn ship_motion(seed: u64, yaw0_rad: f64) -> ShipMotion {
    let mut rng = crate::stream(seed, crate::RNG_STREAM_SCENARIO);
    let deg = |v: &[(f64, f64)]| -> Vec<(f64, f64)> {
        v.iter().map(|&(a, f)| (a.to_radians(), f)).collect()
    };
    let roll = random_sines(&mut rng, &deg(&SHIP_ROLL));
    let pitch = random_sines(&mut rng, &deg(&SHIP_PITCH));
    let yaw = random_sines(&mut rng, &deg(&SHIP_YAW));
    let north = random_sines(&mut rng, &SHIP_SURGE);
    let east = random_sines(&mut rng, &SHIP_SURGE);
    let down = random_sines(&mut rng, &SHIP_HEAVE);
    let speed_m_s = uniform(&mut rng, 0.5, 1.5);
    ShipMotion {
        roll,
        pitch,
        yaw0_rad,
        yaw,
        wave: [north, east, down],
        speed_m_s,
    }
}

/// Turn-on gyro bias of the ship for `seed`, rad/s: 0.3–0.5 °/s with random signs on x
/// and y, U(−0.3, 0.3) °/s on z (stream [`crate::RNG_STREAM_BIAS_DRAW`]).
#[must_use]
pub fn ship_turn_on_bias_rad_s(seed: u64) -> [f64; 3] {
    let mut rng = crate::stream(seed, crate::RNG_STREAM_BIAS_DRAW);
    let x = sign(&mut rng) * uniform(&mut rng, 0.3, 0.5);
    let y = sign(&mut rng) * uniform(&mut rng, 0.3, 0.5);
    let z = uniform(&mut rng, -0.3, 0.3);
    [x, y, z].map(f64::to_radians)
}

fn seg(t0: f64, len: f64, axis: Vec3, angle_deg: f64, shift: Vec3) -> RotSegment {
    RotSegment {
        t0_s: t0,
        t1_s: t0 + len,
        axis: crate::motion::unit(axis),
        profile: RotProfile::Smooth {
            angle_rad: angle_deg.to_radians(),
        },
        shift_ned_m: shift,
    }
}

/// The trajectory of `scenario` with initial heading `yaw0_deg`, gravity `g` and `seed`
/// (the ship's motion is drawn per seed).
pub(crate) fn motion(scenario: Scenario, yaw0_deg: f64, gravity_m_s2: f64, seed: u64) -> Motion {
    let yaw0 = yaw0_deg.to_radians();
    let q = |r: f64, p: f64, y: f64| quat_from_euler(r.to_radians(), p.to_radians(), y);
    match scenario {
        Scenario::S2 | Scenario::S1 | Scenario::Vehicle | Scenario::Road => {
            Motion::Euler(timeline(scenario, yaw0_deg, gravity_m_s2))
        }
        Scenario::Ship => Motion::Ship(ship_motion(seed, yaw0)),
        Scenario::Shock => Motion::Rot(RotMotion::new(q(5.0, -3.0, yaw0), Vec::new())),
        Scenario::GapTurn => {
            let q0 = q(0.0, 0.0, yaw0);
            let q1 = q(60.0, -30.0, yaw0 + 45f64.to_radians());
            let (axis, angle) = relative_axis_angle(q0, q1);
            let (g0, g1) = GAP_TURN_GAP_S;
            Motion::Rot(RotMotion::new(
                q0,
                vec![seg(
                    g0 + 2.0,
                    g1 - g0 - 4.0,
                    axis,
                    angle.to_degrees(),
                    [0.3, -0.2, -0.1],
                )],
            ))
        }
        Scenario::SpinStart => {
            let w0 = SPIN_START_REV_S * std::f64::consts::TAU;
            Motion::Rot(RotMotion::new(
                q(10.0, -5.0, yaw0),
                vec![RotSegment {
                    t0_s: 0.0,
                    t1_s: SPIN_START_END_S,
                    axis: crate::motion::unit([0.3, 0.0, 1.0]),
                    profile: RotProfile::SpinDown {
                        rate_rad_s: w0,
                        hold_s: 1.0,
                    },
                    shift_ned_m: [0.0; 3],
                }],
            ))
        }
        Scenario::Tumble => {
            let shifts: [Vec3; 3] = [[0.05, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, -0.04]];
            let segments = TUMBLE_SEGMENTS
                .iter()
                .enumerate()
                .map(|(i, &(t0, len, axis, angle))| seg(t0, len, axis, angle, shifts[i % 3]))
                .collect();
            Motion::Rot(RotMotion::new(q(3.0, -2.0, yaw0), segments))
        }
        Scenario::Aerobatic => {
            let segments = AEROBATIC_SEGMENTS
                .iter()
                .map(|&(t0, len, axis, angle)| seg(t0, len, axis, angle, [0.0; 3]))
                .collect();
            Motion::Rot(RotMotion::new(q(0.0, 0.0, yaw0), segments).flying(AEROBATIC_SPEED_M_S))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Accumulated round-off of summing a few dozen rate×duration products, rad or m/s.
    const ACCUM_TOL: f64 = 1e-9;

    #[test]
    fn fault_windows_match_the_motions() {
        match motion(Scenario::Tumble, 0.0, 9.80665, 1) {
            Motion::Rot(m) => assert_eq!(m.motion_end_s(), TUMBLE_END_S),
            _ => panic!("tumble is a rotation motion"),
        }
        match motion(Scenario::SpinStart, 0.0, 9.80665, 1) {
            Motion::Rot(m) => assert_eq!(m.motion_end_s(), SPIN_START_END_S),
            _ => panic!("spin-start is a rotation motion"),
        }
        assert_eq!(TUMBLE_SEGMENTS[0].0, TUMBLE_START_S);
    }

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
