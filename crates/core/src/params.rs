//! Tuning parameters, in physical units, independent of the sample rate.
//!
//! [`Params`] holds every parameter of ALGORITHM.md §10 with its documented
//! default. [`Params::default()`] is [`Mode::Recommended`];
//! [`Params::paper()`] is the paper as printed ([`Mode::Paper`]). The values
//! are converted once, for the nominal sample period, into [`Coefficients`]
//! when the estimator is built, and validated there ([`ParamError`]).

use crate::real::Real;
use core::fmt;

const DEG: f64 = core::f64::consts::PI / 180.0;
/// Standard gravity (m/s²), CGPM 1901.
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

/// Which reading of the paper a parameter set follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// The equations as printed, with only the fixes needed to run at all
    /// (ALGORITHM.md, introduction). Diverges on every scenario: kept for
    /// regression and ablation.
    Paper,
    /// All resolutions R-01…R-22 applied (the default).
    #[default]
    Recommended,
}

impl Mode {
    /// Lower-case name used on the command line (`paper`, `recommended`).
    pub const fn name(self) -> &'static str {
        match self {
            Mode::Paper => "paper",
            Mode::Recommended => "recommended",
        }
    }
}

/// Rule for the external-acceleration model gain `k_a` (eq. 28, R-14).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KaRule {
    /// (A) two-level: `k_a = k_a0` when acceleration is detected, `k_a0/2` otherwise.
    TwoLevel,
    /// (C) reset/decay: `k_a = k_a0` when detected, else half the previous value.
    ResetDecay,
}

/// How the gyro-bias window propagates the start accelerometer sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WindowPropagation {
    /// Eq. 35/42: `U = I + Δt Σ[ω×]`, `H_b = −T_w[y0×]`; the window is abandoned
    /// once the accumulated rotation exceeds `bias_window_max_rotation_rad`.
    FirstOrder,
    /// Exact per-step rotation (Rodrigues) of `v` with its Jacobian `J = ∂v/∂b`.
    Exact,
}

/// When the gyro-bias filter is updated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BiasUpdate {
    /// Once per window, at its end, when the end sample is quiet (recommended).
    PerWindow,
    /// Every sample inside the window with the growing length (paper).
    PerSample,
}

/// Measurement covariance of the gyro-bias filter (eq. 44, R-19).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BiasNoiseModel {
    /// Eq. 44 as printed: `R_b = R_A + α·λ_b·I`.
    Paper,
    /// `R_b = 2R_A + T_w N_g² [y0×][y0×]ᵀ + σ_floor² I (+ α·λ_b·I)`.
    Propagated,
}

/// Rotation step of the tilt filter's prediction (eq. 11–14).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TiltPropagation {
    /// Eq. 14: `A = I − Δt[ω̂×]` (first order, as printed).
    FirstOrder,
    /// `A = Exp(−Δt ω̂)` (Rodrigues): exact for a constant rate over the step.
    Exact,
}

/// Shape of the gyro-carried low-pass on the tilt measurement (`accel_lowpass_s`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccelLowpass {
    /// First order, `β = Δt/(τ + Δt)` per step.
    FirstOrder,
    /// Second-order Butterworth with cut-off `√2/(2π τ)` (bilinear transform at the
    /// nominal period): −40 dB/decade above the cut-off instead of −20.
    Butterworth,
}

/// Which gyro sample drives the step from sample k−1 to k.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GyroInterpolation {
    /// `ω_{k−1}` held over the step (forward Euler, as the paper's indices).
    Previous,
    /// `(ω_{k−1} + ω_k)/2` (midpoint of the two samples).
    Midpoint,
    /// The midpoint plus the second-order term `Δt (ω_{k−1} × ω_k)/12` of a rate that
    /// varies linearly over the step.
    Coning,
    /// `ω_k` over the step that ends at sample k: right for gyros whose sample is the
    /// mean rate over the preceding interval (digitally filtered MEMS outputs).
    Current,
}

/// The yaw rate compared with the GNSS de-weighting threshold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum YawRateSource {
    /// The Euler yaw rate `ψ̇` of eq. 46 (default).
    EulerRate,
    /// The bias-corrected body z rate `|ω̂_z|`.
    BodyZ,
}

/// What carries the unit: how far the GNSS course may be from the heading (issue 16).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Platform {
    /// Wheeled vehicle: course = heading + a constant mount yaw, up to a small tyre slip
    /// (default).
    Ground,
    /// Vessel: leeway and current put the course a few degrees off the heading, slowly
    /// changing. Waves accelerate it in surge and sway: the tilt's GNSS acceleration
    /// compensation adds what the turn term does not explain
    /// ([`crate::estimator::UnturnedAccel`]).
    Marine,
    /// Aircraft: wind crab and sideslip, changing with every turn; the course is a weak
    /// heading measurement after initialisation, acceleration matching does the work.
    /// Manoeuvres are not only turns: the compensation adds the rest, as for `Marine`.
    Air,
}

/// The external-acceleration detector threshold `τ_a` (§4.1, R-13).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DetectorThreshold {
    /// `τ_a = margin + σ_a`, with `σ_a = N_a/√Δt` the per-sample accelerometer noise.
    Auto {
        /// Margin above the per-sample noise, m/s² (default 0.05).
        margin_m_s2: f64,
    },
    /// A fixed threshold on the RMS of `|y| − g`, m/s² (vehicles: 3× idle RMS, 0.1–0.3).
    Fixed {
        /// Threshold, m/s².
        threshold_m_s2: f64,
    },
}

/// Every tuning parameter of the cascade (ALGORITHM.md §10), in physical units.
///
/// Build with `Params { field: value, ..Params::default() }`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Gravity magnitude `g`, m/s². Default 9.80665 (paper 9.8). Must match the
    /// data: an error leaks into the detector statistic and into `a⁺`.
    pub gravity_m_s2: f64,
    /// Gyro white-noise density `N_g`, rad/s/√Hz. Default 0.01 °/s/√Hz (consumer MEMS;
    /// ADIS16488: 0.0043). Sets `Q_G = (N_g²/Δt) I` (eq. 17) and the heading process noise.
    /// Range [1e−9, 1e6] ([`DENSITY_MIN`], [`DENSITY_MAX`]): `N_g²/Δt` must stay a
    /// variance whose products are normal `f32` numbers at 1 Hz to 100 kHz.
    pub gyro_noise_density_rad_s_sqrt_hz: f64,
    /// Accelerometer white-noise density `N_a`, m/s²/√Hz. Default 300 µg/√Hz
    /// (ADIS16488: 49 µg/√Hz). Sets `R_A = (N_a²/Δt) I` (eq. 23); inflate for vibration.
    /// Range [1e−9, 1e6] ([`DENSITY_MIN`], [`DENSITY_MAX`]), as `N_g`.
    pub accel_noise_density_m_s2_sqrt_hz: f64,

    // ---- tilt filter (filter 1) ----
    /// Initial covariance of each component of the down vector `x`, dimensionless².
    /// Default 1e−4 (≈ 0.6° 1σ); use 1e−2 for a dynamic start (§8).
    /// Range [1e−18, 10] ([`VARIANCE_MIN`]: products of two variances below it underflow in
    /// `f32`).
    pub tilt_init_var: f64,
    /// External-acceleration model gain `k_a0` (eq. 7, 28), in `[0, 1)`. Default 0.3;
    /// 0.9 doubles the roll error (§4.2).
    pub ka0: f64,
    /// Rule for `k_a` (eq. 28, R-14). Default [`KaRule::TwoLevel`].
    pub ka_rule: KaRule,
    /// Samples averaged in the innovation statistic `eᵀe` of eq. 27, 1..=16.
    /// Default 1 (as the paper).
    pub innovation_average_samples: usize,
    /// Eq. 27 as printed (`+tr(R_A)`) instead of the solved sign. Default false.
    pub adaptive_noise_literal_sign: bool,
    /// Normalise the down vector after prediction and update. Default true.
    pub normalize_tilt: bool,
    /// Add the bias uncertainty to the tilt process noise, `Δt² x̃ P_b x̃ᵀ`. Default false.
    pub tilt_bias_uncertainty: bool,
    /// Rotation step of the tilt prediction. Default [`TiltPropagation::Exact`]
    /// (Paper: [`TiltPropagation::FirstOrder`], eq. 14); see docs/extensions.md.
    pub tilt_propagation: TiltPropagation,
    /// Gyro rate used over the step from sample k−1 to k. Default
    /// [`GyroInterpolation::Current`]: a digital MEMS gyro's sample is the mean rate over
    /// the interval it ends (docs/extensions.md). Paper: [`GyroInterpolation::Previous`],
    /// forward Euler with the paper's `t−1` indices.
    pub gyro_interpolation: GyroInterpolation,
    /// Upper bound of the adaptive noise `S_t` of eq. 27, (m/s²)². Default infinity
    /// (unbounded, as the paper). A bound keeps the accelerometer correction from
    /// vanishing during sustained vibration.
    pub adaptive_noise_max_m2_s4: f64,
    /// With the low-pass on, S_t also sees the unfiltered innovation (weighted by
    /// `adaptive_noise_raw_weight`). Default false.
    pub adaptive_noise_from_raw: bool,
    /// Weight of the unfiltered innovation in S_t, in (0, 1]. Default 1.
    pub adaptive_noise_raw_weight: f64,
    /// Time constant of a short second-order low-pass of the gravity reading that is
    /// measured instead of the raw reading while GNSS fixes arrive (gyro-carried like the
    /// long one), s. Engine and road vibration (10–40 Hz, 1–3 m/s² RMS) is white to the
    /// tilt filter and raised its adaptive noise, while a vehicle's own accelerations
    /// (below ~2 Hz) must pass with little lag for the adaptive noise to see them:
    /// 0.1 s puts the cut-off at √2/(2π·0.1) = 2.3 Hz, −25 dB at 10 Hz, with a lag of
    /// about 0.1 s. Default 0.1; 0 measures the raw reading (Paper).
    /// Range 0 or [Δt, 3600 s] ([`TIME_CONSTANT_MAX_S`]).
    pub accel_vibration_lowpass_s: f64,
    /// Length of the gyro-bias motion windows, s: while acceleration is detected (no
    /// quiet window can open) filter 2 opens windows of this length whose end readings
    /// (vibration low-passed) carry the tilt filter's external-acceleration variance.
    /// 0 = off (the specification: skip). Default 10 (Paper: 0).
    pub bias_motion_window_s: f64,
    /// Length of each half of the gyro-bias **GNSS mean windows**, s (extension,
    /// docs/extensions.md). Between three GNSS fixes `t0 < t1 < t2`, each half this long,
    /// the gravity readings of each half are averaged in the sensor frame of `t2`,
    /// carried there by the gyro. Their difference is the bias drift `g |b⊥| T` plus the
    /// change of the mean kinematic acceleration `(v1 − v0)/T − (v2 − v1)/T`, which the
    /// fixes measure: its vertical part is removed always, its horizontal part when the
    /// heading is known (else it is noise of its magnitude). Waves, a vehicle's speed
    /// changes and turns average out of a mean over many seconds, so the bias is learnt
    /// under motion that never lets a quiet window open; the error per window falls as
    /// `|Δv| / (g T²)`. The first window's halves are a quarter of this long and the
    /// second's half, so that a large turn-on bias is learnt within seconds (each window's
    /// own noise says how much it is worth). Once the heading says more than nothing
    /// (σ² < 1/2 rad²: a vector of unknown direction is noise of half its square per
    /// axis) the horizontal part is removed too (what is left is the heading's error, and the vertical bias the
    /// windows do not estimate is then noise of theirs): on a ground vehicle the heading's
    /// variance is first raised by what the courses scatter beyond their noise, since a
    /// course-born heading is off by that. Inert without GNSS. 0 = off. Default 15
    /// (Paper: 0).
    pub bias_gnss_window_s: f64,
    /// Each half of a GNSS mean window also measures gravity for the tilt filter: its
    /// mean reading carried to the present, plus the GNSS mean acceleration's vertical
    /// part, with the horizontal part's magnitude as its noise (extension). Default true
    /// (Paper: false).
    pub tilt_gnss_window: bool,
    /// The acceleration matching also measures the level error for the tilt filter
    /// (extension): over each matching interval (`accel_match_interval_s`, not
    /// overlapping) the GNSS velocity change is the kinematic acceleration, and the
    /// specific force levelled by the tilt and turned to north by the heading must
    /// equal it horizontally; a tilt error `ε` leaks `g ε` of gravity into it. Both sides
    /// cover the same interval of validity time (`gnss_latency_s`), so an acceleration
    /// that changes within a second (waves, a car's pitching on its springs) is compared
    /// like with like, unlike the per-sample compensation, which carries the last
    /// velocity difference forward. Noise per axis: `2σ_v²/Δt²`, `σ_ψ² |F̄|²`, the
    /// matching's floor (`accel_match_noise_m_s2`) and excess. Only with a valid heading;
    /// inert without GNSS. Default true (Paper: false).
    pub tilt_accel_match: bool,
    /// Scale the reported tilt covariance by what a consistency monitor of the tilt
    /// innovations sees (extension): their mean over the filter's memory (averaged at
    /// its own gain) against the variance that mean would have were they white. Wave and
    /// vehicle accelerations stay correlated over many samples, which the per-sample
    /// filter counts as independent readings, so its covariance is too small by about the
    /// number of samples they stay correlated for; a state off by more than its
    /// covariance shows the same way. The reported roll/pitch σ are scaled, and the
    /// GNSS-referenced tilt measurements (mean windows, level residuals, alignments),
    /// independent of those readings, are weighed against the scaled covariance; the
    /// per-sample gains and the tilt variance the heading aiding is given do not change.
    /// Default true (Paper: false).
    pub tilt_sigma_monitor: bool,
    /// In-motion alignment (extension, `alignment.rs`): while the tilt is not anchored by
    /// a rest (the start, after a gap or saturation) and the heading is not valid, the
    /// GNSS velocity change less gravity over each ~1 s fix interval and the specific
    /// force integrated over it (carried by the gyro to the present) are one vector in
    /// two frames; the attitude that fits a few seconds of such pairs (Wahba's problem,
    /// Davenport's q-method) sets roll, pitch and heading at once, when its heading σ is
    /// within 5° and its residuals pass a χ² test. Before that (the first 1.5 s of the
    /// first window), gravity has already fixed the tilt: each fit whose tilt σ is within
    /// 5° is a gravity measurement of the tilt filter (which opens its covariance when the
    /// first reading's acceleration disagrees). A unit that starts in waves or in a
    /// moving vehicle then starts from the attitude instead of from one reading that
    /// holds the external acceleration. Inert without GNSS or without horizontal
    /// acceleration. Default true (Paper: false).
    pub motion_alignment: bool,
    /// The GNSS acceleration that the reading surely holds is a floor of the adaptive
    /// noise `S_t` (extension): all of the last velocity difference where it is not
    /// removed (no heading yet, or `gnss_accel_compensation` off); with the turn term, what
    /// no turn explains over that fix interval (`v_k − Rz(Δχ) v_j`, with the gyro's
    /// heading change: like with like, no lag), less what the platform's compensation
    /// removes. Per axis, less the velocity-difference noise `2σ_v²/Δt²`, and at most the
    /// cap of `adaptive_noise_gnss_cap`. A sample whose innovation happens to be small is
    /// no better gravity than the others: the innovation cannot see an acceleration the
    /// state has taken for tilt. Default true (Paper: false).
    pub adaptive_noise_gnss_floor: bool,
    /// Bound the adaptive noise `S_t` by the kinematic acceleration GNSS saw (the
    /// magnitude of the last velocity differences, which needs no heading, plus their
    /// noise): an innovation beyond what the vehicle's acceleration explains is the
    /// state's own error, and letting it raise `S_t` starved the accelerometer (wave
    /// motion with an unlearnt bias drifted to 91°). Inert without GNSS. Default true
    /// (Paper: false).
    pub adaptive_noise_gnss_cap: bool,
    /// Grow the tilt covariance by the tilt error an uncertain gyro bias causes: a bias
    /// error is constant over the filter's memory, so the tilt σ grows at the bias σ
    /// across the down vector (`σ_b⊥ t`), not as white noise. While the bias is
    /// unlearnt the accelerometer keeps its weight, and a drifting state cannot look
    /// certain. Default false: measured, `ship` 91° → 4.7° but S2 0.041° → 0.050°, V
    /// 0.075° → 0.100°, road 0.41° → 0.63° (a larger `P1` lets the innovation-based
    /// adaptive noise attribute more of a vehicle's acceleration to the state;
    /// docs/extensions.md).
    pub tilt_bias_drift: bool,
    /// With the low-pass measured (no GNSS), form `S_t` from the reading's departure
    /// from its low-pass (the motion the low-pass removes, scaled by the low-pass's
    /// variance gain) instead of from the innovation. The innovation also grows with the
    /// state's own error, so under sustained motion a drifting state raised its own
    /// measurement noise until the accelerometer was no longer used; the motion does
    /// not. Default false: it also does not see a *sustained* acceleration, which the
    /// low-pass passes whole (measured: wave motion with an unlearnt 0.4 °/s bias, 91° →
    /// 6.1° inclination RMSE; S2 without GNSS, coordinated turns, 1.46° → 6.96°;
    /// docs/extensions.md).
    pub adaptive_noise_from_motion: bool,
    /// Gyro scale-factor and misalignment uncertainty, 1σ, dimensionless (0.01 = 1 %).
    /// Adds `(σ_sf |ω̂| Δt)² (|x|² I − x xᵀ)` to the tilt process noise each step, so the
    /// tilt covariance grows during fast rotation. Default 0.01 (Paper: 0, white noise
    /// only).
    /// Range [0, 1] (100 %: beyond it the gyro says nothing about the rate).
    pub gyro_scale_uncertainty: f64,
    /// Time constant of a low-pass filter on the gravity reading, carried in the sensor
    /// frame by the gyro (so rotation does not smear it), whose output replaces `y` in
    /// the tilt measurement, s. It averages vibration and
    /// zero-mean accelerations before the adaptive noise sees them. Default 2 s
    /// (Paper: 0, off); see docs/extensions.md.
    /// Range 0 or [Δt, 3600 s] ([`TIME_CONSTANT_MAX_S`]).
    pub accel_lowpass_s: f64,
    /// Shape of that low-pass. Default [`AccelLowpass::Butterworth`]; see docs/extensions.md.
    pub accel_lowpass_filter: AccelLowpass,
    /// Keep using the low-pass while GNSS velocity fixes arrive (at most 0.5 s old).
    /// Default false: with GNSS the tilt measurement is the unfiltered reading, whose
    /// innovation lets the adaptive noise react at once to a vehicle's sustained
    /// accelerations (turns, braking); the low-pass still runs so that it is ready
    /// when GNSS is lost.
    pub accel_lowpass_with_gnss: bool,
    /// Memory of the tilt filter over which a wrong gyro bias was integrated, s: each
    /// bias update that changes the estimate by `Δb` adds `T² x̃ Δb Δbᵀ x̃ᵀ` to `P1`, so
    /// the tilt error left by the old bias is corrected at once. Default 2 s (Paper: 0,
    /// off); see docs/extensions.md.
    /// Range [0, 3600 s] ([`TIME_CONSTANT_MAX_S`]).
    pub tilt_bias_horizon_s: f64,
    /// Optional inflation `R1 += α λ_1 I` when acceleration is detected (§4.3), (m/s²)².
    /// Default 0 (off: the paper does not gate filter 1 with α).
    /// Range [0, 1e18] ([`VARIANCE_MAX`]).
    pub tilt_accel_inflation_m2_s4: f64,

    // ---- detector ----
    /// Detector window `T_det`, s. Default 0.25 (25 samples at 100 Hz).
    pub detector_window_s: f64,
    /// Detector threshold `τ_a`. Default `Auto { margin 0.05 m/s² }`.
    /// Range: margin [0, 1e9] m/s², fixed threshold (0, 1e9] m/s² ([`SIGMA_MAX`]; the
    /// threshold is squared).
    pub detector_threshold: DetectorThreshold,
    /// Hold-off `T_hold`: keep `α = 1` this long after the last detection, s. Default 0.
    /// Range [0, 3600 s] ([`TIME_CONSTANT_MAX_S`]).
    pub detector_hold_s: f64,

    // ---- gyro-bias filter (filter 2) ----
    /// Bias correlation time `τ_b` of the Gauss–Markov model (eq. 30), s:
    /// `k_b = exp(−Δt/τ_b)`. Default `f64::INFINITY` (`k_b = 1`, random walk, R-15).
    /// Range [Δt, ∞] (a shorter correlation is white noise, not a bias).
    pub bias_correlation_time_s: f64,
    /// Bias random walk `σ_rw`, rad/s/√s: `q_b = σ_rw² Δt` per step. Default 1e−5.
    /// Range [0, 1] ([`BIAS_SIGMA_MAX_RAD_S`]).
    pub bias_random_walk_rad_s_sqrt_s: f64,
    /// Initial bias 1σ, rad/s. Default 0.5 °/s (consumer turn-on bias; ADIS16488: 0.2 °/s).
    /// Range [1e−9, 1] ([`SIGMA_MIN`], [`BIAS_SIGMA_MAX_RAD_S`]).
    pub bias_init_sigma_rad_s: f64,
    /// Bias window length `T_b`, s. Default 1.0 (§5.4).
    pub bias_window_s: f64,
    /// Window propagation. Default [`WindowPropagation::Exact`]. First order (with
    /// the `Θ_max` abandon rule) scores the same on S2, V and the recordings at a sixth of
    /// the cost, but its `gΘ²/2` truncation corrupts the bias under sustained rotation of
    /// 5–13 °/s (3° of tilt error on the smooth-rotation test of `crates/baselines`).
    pub bias_window_propagation: WindowPropagation,
    /// `Θ_max` for first-order windows: abandon past this accumulated rotation, rad. Default 10°.
    pub bias_window_max_rotation_rad: f64,
    /// Update policy. Default [`BiasUpdate::PerWindow`].
    pub bias_update: BiasUpdate,
    /// Subtract filter 1's `a⁺` in the observation (eq. 41 as printed; R-17). Default false.
    pub bias_subtract_accel_estimate: bool,
    /// Measurement-noise model. Default [`BiasNoiseModel::Propagated`].
    pub bias_noise_model: BiasNoiseModel,
    /// Noise floor `σ_floor` of `R_b`, m/s². Default 0.02 (unmodelled vibration).
    /// Range [0, 1e9] ([`SIGMA_MAX`]).
    pub bias_noise_floor_m_s2: f64,
    /// Innovation gate of the bias update: an update whose normalised innovation
    /// `νᵀ S⁻¹ ν` exceeds this is rejected (counted and flagged). Default 16.27, the
    /// 99.9 % point of χ² with 3 degrees of freedom; `f64::INFINITY` disables it (Paper).
    /// Not in the paper: it stops an undetected acceleration at a window end (§4.1, §5.5)
    /// from corrupting the bias by several °/s.
    pub bias_innovation_gate: f64,
    /// Largest gyro bias the filter may estimate, per axis, rad/s. Default 0.35 (20 °/s).
    /// A numerical guard (not in the paper): it keeps the diverging Paper mode finite.
    /// Range (0, 1] ([`BIAS_SIGMA_MAX_RAD_S`]: with a limit of 4e3 rad/s the diverging
    /// Paper bias estimate fed the first-order tilt step `|ω − b̂|Δt ≫ 1`, a zero roll σ).
    pub bias_limit_rad_s: f64,
    /// `λ_b` of eq. 44, (m/s²)²: `R_b += α λ_b I`. `f64::INFINITY` (default) skips
    /// the update when acceleration is detected at the window end; paper: 1.
    /// Range [0, 1e18] ([`VARIANCE_MAX`]) or ∞.
    pub bias_accel_inflation_m2_s4: f64,

    /// Rest detection feeding the bias filter (extension, `rest.rs`). Default true
    /// (Paper: false).
    pub rest_detection: bool,
    /// Rest: largest bias-corrected gyro norm, rad/s. Default 2 °/s.
    /// Range (0, 1e9] (compared as a square).
    pub rest_gyro_threshold_rad_s: f64,
    /// Rest: largest change of the gravity reading from the start of the rest, m/s². Default 0.5.
    /// Range (0, 1e9] (compared as a square).
    pub rest_accel_threshold_m_s2: f64,
    /// Rest: minimum duration, and the length of each rest measurement, s. Default 1.5.
    /// Range (0, 3600 s] ([`TIME_CONSTANT_MAX_S`]).
    pub rest_min_s: f64,
    /// Rest: 1σ floor of the rest bias measurement (unmodelled tremor, drift), rad/s.
    /// Default 0.02 °/s.
    /// Range [0, 1e9] ([`SIGMA_MAX`]).
    pub rest_noise_floor_rad_s: f64,

    // ---- heading filter (filter 3) ----
    /// GNSS horizontal velocity noise `σ_v` per axis, m/s: `R_ψ = (σ_v/v_h)²`. Default 0.05.
    /// Range [1e−9, 1e9] ([`SIGMA_MIN`], [`SIGMA_MAX`]).
    pub gnss_velocity_noise_m_s: f64,
    /// Speed gate `v_min`: GNSS course used only at or above this horizontal speed, m/s. Default 2.
    /// Range: finite, ≥ `gnss_velocity_noise_m_s` (the course σ `σ_v/v` at the gate
    /// is at most 1 rad; below, `(σ_v/v)²` overflows `f32` as `v` → 0).
    pub gnss_min_speed_m_s: f64,
    /// Yaw-rate gate `r_th`, rad/s: above it `R_ψ` is multiplied by κ. Default 3 °/s.
    pub yaw_rate_threshold_rad_s: f64,
    /// The rate compared with `r_th`. Default [`YawRateSource::EulerRate`].
    pub yaw_rate_source: YawRateSource,
    /// GNSS de-weighting factor κ during fast yaw (≥ 1). Default 10.
    /// Range [1, 1e6] ([`DEWEIGHT_MAX`]: a σ 1000× larger, beyond which the fix says nothing).
    pub gnss_deweight_factor: f64,
    /// Subtract a kinematic acceleration from GNSS (the turn term of
    /// `gnss_accel_turn_rate`, or the difference of consecutive GNSS velocities), rotated
    /// into the sensor frame with the current attitude, from the tilt measurement
    /// (extension). Default true (Paper: false). Inert without GNSS.
    pub gnss_accel_compensation: bool,
    /// In that compensation, use only the turning acceleration `ψ̇ e3 × v`, from the gyro's
    /// heading rate and the last GNSS velocity turned to the present, instead of the
    /// difference of consecutive GNSS velocities, which lags a turn's onset and end by a
    /// fix interval and carries the velocity noise; along-track and vertical accelerations
    /// are left to the adaptive noise (on the ground; for `platform` marine and air the
    /// noise-weighted rest of the velocity change is added). Default true (Paper: false).
    pub gnss_accel_turn_rate: bool,
    /// Use the 2-state heading filter `[ψ, b_z]` (§6): the GNSS course also estimates
    /// the residual z-gyro bias. Default false, as the specification: with rest detection
    /// the 1-state filter is better on S2, V and gis-drive; without rest detection the
    /// 2-state filter cuts S2 heading RMSE from 0.19–0.62° to 0.07° (docs/extensions.md).
    pub heading_bias_state: bool,
    /// With the 1-state heading filter, carry the heading's covariance with filter 2's
    /// z-bias error (a consider term, extension): that error is constant over the
    /// heading's memory, so the heading error it causes grows linearly and the heading σ
    /// grows with it until a course or an acceleration matching measures it, instead of
    /// the white-noise `Δt² P_b,zz` of §6.1 alone. Default true (Paper false): heading
    /// RMSE on `ship` 7.6–9.5° → 1.3–2.6° with a σ that covers it (with
    /// `course_adaptive_noise` and the GNSS mean windows' mean down vector), S2, road and
    /// gis-drive 5–30 % better, V within 0.004° (docs/extensions.md).
    pub heading_bias_consider: bool,
    /// Propagate the heading with the attitude itself instead of eq. 46's Euler rate: the
    /// rotation of the previous down vector and heading is carried by the gyro step, brought
    /// onto the tilt filter's new down vector by the least rotation, and its ZYX yaw taken
    /// (extension, [`crate::math::yaw_increment`]). Nothing is singular at pitch ±90°
    /// (eq. 46 divides by cos θ), and a tilt correction no longer turns the attitude about
    /// the vertical (with ψ held, a roll change δφ turns it by −sin θ δφ). Default true
    /// (Paper false): `aerobatic` (loops, dives to −75°) as an aircraft, heading away from
    /// the vertical 10.2/9.7/5.0° → 0.19/0.23/0.36° (seeds 1–3); S2, V and road within
    /// 0.001°, `ship` within 0.006° (docs/extensions.md).
    pub heading_attitude_propagation: bool,
    /// Course innovations beyond their predicted variance `P_ψ + R_ψ` raise `R_ψ` by that
    /// excess (covariance matching over the last 30 courses, as the acceleration
    /// matching's magnitude residuals): a course that departs from the heading more than
    /// the velocity noise says (sway of a vessel at walking speed, sideslip) weighs what
    /// it is worth. Default true (Paper false).
    pub course_adaptive_noise: bool,
    /// Initial 1σ of the heading filter's residual z bias (2-state filter), rad/s.
    /// Default 0.1 °/s.
    /// Range [1e−9, 1] ([`BIAS_SIGMA_MAX_RAD_S`]: far larger variances cancel the 2-state
    /// heading variance to 0 in `f32`).
    pub heading_bias_init_sigma_rad_s: f64,
    /// Random walk of the heading filter's residual z bias, rad/s/√s. Default 3e−4
    /// (it also absorbs the slow drift of filter 2's z estimate).
    /// Range [0, 1] ([`BIAS_SIGMA_MAX_RAD_S`]).
    pub heading_bias_random_walk_rad_s_sqrt_s: f64,

    // ---- heading aiding (issue 16, docs/extensions.md "Heading aiding") ----
    /// Platform: the extra variance of the course as a heading measurement and how fast the
    /// course-to-heading offset (mount yaw, leeway, crab) may change. Default
    /// [`Platform::Ground`]: course σ += 0.2° (tyre slip), offset random walk 0.002 °/√s;
    /// Marine: 2°, 0.05 °/√s; Air: 5°, 0.3 °/√s. Paper: Ground with acceleration matching
    /// off, i.e. the course alone (eq. 48).
    pub platform: Platform,
    /// GNSS velocity latency, s: a fix stamped `t` describes `t − latency`. The course is
    /// compared with the heading of that time (the gyro heading change since then is
    /// added to it) and the acceleration matching uses the specific force of that time.
    /// Default 0 (Paper 0); `cascade-ahrs latency` estimates it. Range [0, 1].
    pub gnss_latency_s: f64,
    /// No heading from the course while the rest detector holds a rest, nor, before the
    /// heading is known, while the IMU has been still for 0.5 s (a receiver's start-up
    /// velocity is not motion the IMU saw). Default true (Paper false).
    pub heading_rest_gate: bool,
    /// Consecutive consistent fixes (course minus gyro heading change within
    /// max(10°, 3σ)) needed to initialise the heading, and the number of consecutive
    /// acceleration-matching disagreements (beyond 4σ) that re-initialise it. Default 3
    /// (Paper 1, and no re-initialisation). Range 1..=16.
    pub heading_init_fixes: usize,
    /// Acceleration matching: heading = angle(GNSS horizontal acceleration) −
    /// angle(level-frame specific force) over the same interval; also estimates the
    /// course-to-heading offset (mount yaw). Default true (Paper false).
    pub accel_match: bool,
    /// Velocity-difference interval of the acceleration matching, s (the noise
    /// `σ_a = √2 σ_v/Δt` falls with it, the time resolution worsens). Default 1.0.
    /// Range [0.2, 1.5].
    pub accel_match_interval_s: f64,
    /// Smallest horizontal acceleration used by the matching, m/s² (besides 3σ of
    /// its noise). Default 0.5.
    pub accel_match_min_m_s2: f64,
    /// Error floor of the acceleration matching, m/s² (1σ per axis, added to the
    /// velocity-difference noise and the tilt error `g σ_tilt`): scale factor,
    /// misalignment, vibration left after averaging, receiver velocity filtering. The
    /// error beyond it is estimated from the matchings themselves
    /// (`Internals::accel_match_excess_m2_s4`), so it is a floor, not a tuning. Default 0.1.
    /// Range [1e−9, 1e9] ([`SIGMA_MIN`], [`SIGMA_MAX`]).
    pub accel_match_noise_m_s2: f64,
    /// Yaw of the IMU relative to the direction of travel, ° (heading − course on a
    /// straight level road): the prior of the estimated course-to-heading offset. The
    /// course measures `course + mount yaw`. Default 0. Set it (and a small
    /// `mount_yaw_sigma_deg`) when known. Range [−180, 180].
    pub mount_yaw_deg: f64,
    /// 1σ of that prior, °. Default 2; 0.1 for a measured mount. Without `accel_match`
    /// the offset is not estimated and this σ is not added to the course variance.
    /// Range [1e−6°, 180°] (its variance in rad² stays ≥ 1e−18; half a turn is no prior).
    pub mount_yaw_sigma_deg: f64,

    // ---- faults and consistency (extensions, docs/extensions.md) ----
    /// Gyro measurement range, °/s (a datasheet figure, hence degrees). A sample with any
    /// axis at or beyond it is saturated: the rotation of the step is unknown, so the tilt
    /// covariance is opened by the angle the range allows over the step, the bias window
    /// and rest interval restart, and `SATURATED` is flagged. Default 2000;
    /// `f64::INFINITY` disables (Paper).
    /// Range (0, 1e6] or ∞ ([`GYRO_RANGE_MAX_DPS`]: a saturated step opens the tilt
    /// variance by `(range·Δt)²`, which stays ≤ 1e18 for steps up to `max_gap_s`).
    pub gyro_range_dps: f64,
    /// Accelerometer measurement range, in units of g (a datasheet figure). A sample with
    /// any axis at or beyond it is not used as a gravity measurement (the tilt update, the
    /// bias window and the rest interval skip it; the detector still sees its norm, which
    /// flags acceleration) and `SATURATED` is flagged. Default 16; `f64::INFINITY`
    /// disables (Paper).
    pub accel_range_g: f64,
    /// While the rest detector holds a rest (and GNSS, if any, reports no motion), the
    /// accelerometer reads gravity alone: the tilt update uses no external-acceleration
    /// model and no adaptive noise, and a disagreement beyond the covariance re-opens it
    /// (the state cannot hold an attitude the accelerometer contradicts; each such
    /// re-opening is counted and flagged `TILT_REOPENED`). Default true (Paper: false).
    pub rest_tilt_trust: bool,
    /// Accelerometer bias 1σ that is not estimated, m/s². A constant bias `b` tilts the
    /// gravity reading by `b/g` rad, which no amount of averaging removes; it is added to
    /// the reported roll and pitch variances (a consider covariance: the filter gains
    /// are unchanged). Default 0.03 (about 3 mg: a calibrated MEMS accelerometer);
    /// 0 reports the filter covariance alone (Paper).
    /// Range [0, 1e9] ([`SIGMA_MAX`]).
    pub accel_bias_sigma_m_s2: f64,

    // ---- time handling ----
    /// A time step longer than this is a gap: the step is not integrated, the bias
    /// window and detector restart, covariances are re-opened, and `GAP` is flagged, s.
    /// Default 0.25. Must exceed 1.5× the nominal sample period.
    /// Range (1.5 Δt, 3600 s] ([`TIME_CONSTANT_MAX_S`]: over a longer step the gyro says
    /// nothing, and the step's process noise would overflow `f32`).
    pub max_gap_s: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self::recommended()
    }
}

impl Params {
    /// The parameter set of a [`Mode`].
    pub fn for_mode(mode: Mode) -> Self {
        match mode {
            Mode::Paper => Self::paper(),
            Mode::Recommended => Self::recommended(),
        }
    }

    /// [`Mode::Recommended`]: ALGORITHM.md §10 defaults, all resolutions applied.
    pub fn recommended() -> Self {
        Params {
            gravity_m_s2: STANDARD_GRAVITY_M_S2,
            gyro_noise_density_rad_s_sqrt_hz: 0.01 * DEG,
            accel_noise_density_m_s2_sqrt_hz: 300e-6 * STANDARD_GRAVITY_M_S2,
            tilt_init_var: 1e-4,
            ka0: 0.3,
            ka_rule: KaRule::TwoLevel,
            innovation_average_samples: 1,
            adaptive_noise_literal_sign: false,
            normalize_tilt: true,
            tilt_bias_uncertainty: false,
            tilt_propagation: TiltPropagation::Exact,
            gyro_interpolation: GyroInterpolation::Current,
            adaptive_noise_max_m2_s4: f64::INFINITY,
            accel_lowpass_s: 2.0,
            accel_lowpass_filter: AccelLowpass::Butterworth,
            accel_lowpass_with_gnss: false,
            tilt_bias_horizon_s: 2.0,
            gyro_scale_uncertainty: 0.01,
            adaptive_noise_from_raw: false,
            adaptive_noise_raw_weight: 1.0,
            adaptive_noise_from_motion: false,
            tilt_bias_drift: false,
            accel_vibration_lowpass_s: 0.1,
            adaptive_noise_gnss_cap: true,
            bias_motion_window_s: 10.0,
            bias_gnss_window_s: 15.0,
            tilt_gnss_window: true,
            tilt_accel_match: true,
            tilt_sigma_monitor: true,
            motion_alignment: true,
            adaptive_noise_gnss_floor: true,
            tilt_accel_inflation_m2_s4: 0.0,
            detector_window_s: 0.25,
            detector_threshold: DetectorThreshold::Auto { margin_m_s2: 0.05 },
            detector_hold_s: 0.0,
            bias_correlation_time_s: f64::INFINITY,
            bias_random_walk_rad_s_sqrt_s: 1e-5,
            bias_init_sigma_rad_s: 0.5 * DEG,
            bias_window_s: 1.0,
            bias_window_propagation: WindowPropagation::Exact,
            bias_window_max_rotation_rad: 10.0 * DEG,
            bias_update: BiasUpdate::PerWindow,
            bias_subtract_accel_estimate: false,
            bias_noise_model: BiasNoiseModel::Propagated,
            bias_noise_floor_m_s2: 0.02,
            bias_accel_inflation_m2_s4: f64::INFINITY,
            bias_innovation_gate: 16.27,
            bias_limit_rad_s: 0.35,
            rest_detection: true,
            rest_gyro_threshold_rad_s: 2.0 * DEG,
            rest_accel_threshold_m_s2: 0.5,
            rest_min_s: 1.5,
            rest_noise_floor_rad_s: 0.02 * DEG,
            gnss_velocity_noise_m_s: 0.05,
            gnss_min_speed_m_s: 2.0,
            yaw_rate_threshold_rad_s: 3.0 * DEG,
            yaw_rate_source: YawRateSource::EulerRate,
            gnss_deweight_factor: 10.0,
            gnss_accel_compensation: true,
            gnss_accel_turn_rate: true,
            heading_bias_state: false,
            heading_bias_consider: true,
            heading_attitude_propagation: true,
            course_adaptive_noise: true,
            heading_bias_init_sigma_rad_s: 0.1 * DEG,
            heading_bias_random_walk_rad_s_sqrt_s: 3e-4,
            platform: Platform::Ground,
            gnss_latency_s: 0.0,
            heading_rest_gate: true,
            heading_init_fixes: 3,
            accel_match: true,
            accel_match_interval_s: 1.0,
            accel_match_min_m_s2: 0.5,
            accel_match_noise_m_s2: 0.1,
            mount_yaw_deg: 0.0,
            mount_yaw_sigma_deg: 2.0,
            max_gap_s: 0.25,
            gyro_range_dps: 2000.0,
            accel_range_g: 16.0,
            rest_tilt_trust: true,
            accel_bias_sigma_m_s2: 0.03,
        }
    }

    /// [`Mode::Paper`]: the equations as printed (ALGORITHM.md, "Mode::PaperLiteral").
    ///
    /// Only the fixes needed to run at all: frames and sign, eq. 1 and 2
    /// typos, bias-corrected gyro in filter 1, `L_b` in samples
    /// and the window logic of R-20 with per-sample updates. Everything else
    /// is literal: eq. 27 with `+tr(R_A)` (clamped at 0), k_a rule (A), eq. 41 with
    /// `a⁺`, first-order U, `R_b = R_A + α I`, no normalisation, g = 9.8.
    pub fn paper() -> Self {
        Params {
            gravity_m_s2: 9.8,
            adaptive_noise_literal_sign: true,
            normalize_tilt: false,
            bias_window_propagation: WindowPropagation::FirstOrder,
            bias_update: BiasUpdate::PerSample,
            bias_subtract_accel_estimate: true,
            bias_noise_model: BiasNoiseModel::Paper,
            bias_noise_floor_m_s2: 0.0,
            bias_accel_inflation_m2_s4: 1.0,
            heading_bias_state: false,
            heading_bias_consider: false,
            heading_attitude_propagation: false,
            course_adaptive_noise: false,
            bias_innovation_gate: f64::INFINITY,
            tilt_propagation: TiltPropagation::FirstOrder,
            gyro_interpolation: GyroInterpolation::Previous,
            gyro_scale_uncertainty: 0.0,
            rest_detection: false,
            accel_lowpass_s: 0.0,
            accel_lowpass_filter: AccelLowpass::FirstOrder,
            accel_lowpass_with_gnss: true,
            tilt_bias_horizon_s: 0.0,
            gnss_accel_compensation: false,
            gnss_accel_turn_rate: false,
            gyro_range_dps: f64::INFINITY,
            accel_range_g: f64::INFINITY,
            rest_tilt_trust: false,
            accel_bias_sigma_m_s2: 0.0,
            accel_vibration_lowpass_s: 0.0,
            adaptive_noise_gnss_cap: false,
            bias_motion_window_s: 0.0,
            bias_gnss_window_s: 0.0,
            tilt_gnss_window: false,
            tilt_accel_match: false,
            tilt_sigma_monitor: false,
            motion_alignment: false,
            adaptive_noise_gnss_floor: false,
            heading_rest_gate: false,
            heading_init_fixes: 1,
            accel_match: false,
            ..Self::recommended()
        }
    }
}

/// A parameter outside its allowed range, named.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamError {
    /// The offending field of [`Params`] (or `sample_period_s`).
    pub field: &'static str,
    /// Its value (as f64; enums and counts converted).
    pub value: f64,
    /// The allowed range, in words.
    pub allowed: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "parameter `{}` = {} is out of range: allowed {}",
            self.field, self.value, self.allowed
        )
    }
}

impl core::error::Error for ParamError {}

/// Capacity of the detector ring buffer (blocks of samples); longer windows are
/// summed in blocks of several samples so the state stays small (§4.1, §12).
pub const DETECTOR_CAPACITY: usize = 64;
/// Capacity of the innovation-averaging buffer.
pub const INNOVATION_CAPACITY: usize = 16;

/// Parameters converted for a nominal sample period (the VQF "coefficients").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients<T> {
    /// Nominal sample period Δt, s.
    pub dt: T,
    /// Gravity, m/s².
    pub g: T,
    /// `N_g²`, (rad/s)²/Hz: `Q_G·Δt`.
    pub gyro_psd: T,
    /// Per-sample gyro variance `σ_g² = N_g²/Δt`, (rad/s)².
    pub gyro_var: T,
    /// Per-sample accelerometer variance `σ_a² = N_a²/Δt`, (m/s²)² (`R_A = σ_a² I`).
    pub accel_var: T,
    /// Detector threshold `τ_a`, m/s².
    pub detector_threshold: T,
    /// Samples per detector block.
    pub detector_block: usize,
    /// Blocks in the detector window.
    pub detector_blocks: usize,
    /// Hold-off, s.
    pub detector_hold_s: f64,
    /// Bias window length, samples (`N_b`).
    pub bias_window_samples: usize,
    /// Bias random-walk PSD `σ_rw²`, (rad/s)²/s.
    pub bias_rw_psd: T,
    /// `1/τ_b`, 1/s (0 for a random walk).
    pub bias_inv_tau: T,
    /// Initial bias variance, (rad/s)².
    pub bias_init_var: T,
    /// `Θ_max`, rad.
    pub bias_max_rotation: T,
    /// `σ_floor²`, (m/s²)².
    pub bias_floor_var: T,
    /// `λ_b`, (m/s²)² (infinite: skip).
    pub bias_accel_inflation: T,
    /// Bias guard, rad/s.
    pub bias_limit: T,
    /// Innovation gate (χ²), infinite when off.
    pub bias_gate: T,
    /// Rest gyro threshold, rad/s.
    pub rest_gyro_threshold: T,
    /// Rest accelerometer threshold, m/s².
    pub rest_accel_threshold: T,
    /// Rest interval, s.
    pub rest_min_s: T,
    /// Rest measurement floor variance, (rad/s)².
    pub rest_floor_var: T,
    /// `σ_v²`, (m/s)².
    pub gnss_vel_var: T,
    /// `v_min`, m/s.
    pub gnss_min_speed: T,
    /// `r_th`, rad/s.
    pub yaw_rate_threshold: T,
    /// κ.
    pub gnss_deweight: T,
    /// Initial variance of the heading-filter z bias, (rad/s)².
    pub heading_bias_init_var: T,
    /// PSD of the heading-filter z-bias random walk, (rad/s)²/s.
    pub heading_bias_rw_psd: T,
    /// `k_a0`.
    pub ka0: T,
    /// Initial tilt variance.
    pub tilt_init_var: T,
    /// `σ_sf²`.
    pub gyro_scale_var: T,
    /// Low-pass time constant of the tilt measurement, s (0 = off).
    pub accel_lowpass_s: T,
    /// Bias-change horizon of the tilt covariance, s (0 = off).
    pub tilt_bias_horizon_s: T,
    /// Butterworth low-pass `[b0, a1, a2]` at the nominal period (`b1 = 2 b0`, `b2 = b0`).
    pub accel_lowpass_ba: [T; 3],
    /// Variance gain of that low-pass on white noise, `Σ h_k²`.
    pub accel_lowpass_noise_gain: T,
    /// Time constant of the vibration low-pass measured while GNSS-aided, s (0 = raw).
    pub accel_vibration_s: T,
    /// Its Butterworth `[b0, a1, a2]` at the nominal period.
    pub accel_vibration_ba: [T; 3],
    /// Its variance gain on white noise.
    pub accel_vibration_noise_gain: T,
    /// Motion bias window, samples (0 = off).
    pub bias_motion_window_samples: usize,
    /// Bound of `S_t`, (m/s²)².
    pub adaptive_noise_max: T,
    /// `λ_1`, (m/s²)².
    pub tilt_accel_inflation: T,
    /// Innovation-averaging length.
    pub innovation_average: usize,
    /// Gap threshold, s.
    pub max_gap_s: f64,
    /// Gyro range, rad/s (infinite: off).
    pub gyro_range: T,
    /// Accelerometer range, m/s² (infinite: off).
    pub accel_range: T,
    /// `(σ_ba/g)²`, the unestimated accelerometer-bias tilt variance, rad².
    pub accel_bias_tilt_var: T,
}

fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        Err(ParamError {
            field,
            value,
            allowed,
        })
    }
}

fn positive(field: &'static str, v: f64) -> Result<(), ParamError> {
    check(field, v, v.is_finite() && v > 0.0, "a finite value > 0")
}

fn non_negative(field: &'static str, v: f64) -> Result<(), ParamError> {
    check(field, v, v.is_finite() && v >= 0.0, "a finite value >= 0")
}

/// Shortest supported nominal sample period, s (100 kHz). The bounds of
/// [`Params::validate`] are derived for periods from it to 1 s.
pub const SAMPLE_PERIOD_MIN_S: f64 = 1e-5;
/// Smallest σ-like parameter (noise σ, initial σ, floor; in its own unit): its square,
/// 1e−18, times another variance stays a normal `f32`.
pub const SIGMA_MIN: f64 = 1e-9;
/// Largest σ-like parameter: its square, 1e18, times another variance stays finite in `f32`.
pub const SIGMA_MAX: f64 = 1e9;
/// Smallest variance-like parameter, `SIGMA_MIN²`.
pub const VARIANCE_MIN: f64 = 1e-18;
/// Largest variance-like parameter, `SIGMA_MAX²`.
pub const VARIANCE_MAX: f64 = 1e18;
/// Smallest white-noise density (per √Hz): `N²/Δt` ≥ 1e−18 at the longest period, 1 s.
pub const DENSITY_MIN: f64 = 1e-9;
/// Largest white-noise density: `N²/Δt` = 1e17 ≤ [`VARIANCE_MAX`] at the shortest period.
pub const DENSITY_MAX: f64 = 1e6;
/// Longest time constant, hold, rest interval or gap threshold, s (an hour).
pub const TIME_CONSTANT_MAX_S: f64 = 3600.0;
/// Largest `bias_limit_rad_s`, gyro-bias σ (rad/s) and random walk (rad/s/√s): 57 °/s,
/// beyond any gyro's bias. Fuzzing found the 2-state heading variance cancelling to 0 in
/// `f32` at a σ of 1e3, and a bias limit of 4e3 rad/s let Paper's first-order tilt step
/// see `|ω − b̂|Δt ≫ 1` (a zero roll σ).
pub const BIAS_SIGMA_MAX_RAD_S: f64 = 1.0;
/// Largest `gnss_deweight_factor`.
pub const DEWEIGHT_MAX: f64 = 1e6;
/// Largest finite `gyro_range_dps`: `(range·max_gap_s)²` = 3.9e15 rad² ≤ [`VARIANCE_MAX`].
pub const GYRO_RANGE_MAX_DPS: f64 = 1e6;

/// A σ-like parameter: [`SIGMA_MIN`]..=[`SIGMA_MAX`].
fn sigma(field: &'static str, v: f64) -> Result<(), ParamError> {
    check(
        field,
        v,
        (SIGMA_MIN..=SIGMA_MAX).contains(&v),
        "[1e-9, 1e9] (a sigma: its square times another variance must stay a normal f32)",
    )
}

/// A σ-like parameter that may be 0 (off): 0 or up to [`SIGMA_MAX`] (a tiny σ is added
/// to other variances, so it may underflow).
fn sigma_or_zero(field: &'static str, v: f64) -> Result<(), ParamError> {
    check(
        field,
        v,
        (0.0..=SIGMA_MAX).contains(&v),
        "[0, 1e9] (a sigma: its square times another variance must stay finite in f32)",
    )
}

/// A white-noise density: [`DENSITY_MIN`]..=[`DENSITY_MAX`].
fn density(field: &'static str, v: f64) -> Result<(), ParamError> {
    check(
        field,
        v,
        (DENSITY_MIN..=DENSITY_MAX).contains(&v),
        "[1e-9, 1e6] per sqrt(Hz) (the per-sample variance N^2/dt must stay within 1e-18..1e18 \
         at 1 Hz to 100 kHz, where products of two variances are normal f32 numbers)",
    )
}

/// A threshold compared with a squared norm: positive, at most [`SIGMA_MAX`].
fn threshold(field: &'static str, v: f64) -> Result<(), ParamError> {
    check(
        field,
        v,
        v > 0.0 && v <= SIGMA_MAX,
        "(0, 1e9] (compared as a square, which must stay finite in f32)",
    )
}

/// A hold, interval or horizon: at most [`TIME_CONSTANT_MAX_S`].
fn time_span(field: &'static str, v: f64) -> Result<(), ParamError> {
    check(
        field,
        v,
        (0.0..=TIME_CONSTANT_MAX_S).contains(&v),
        "[0, 3600] s (nothing in the cascade remembers longer than an hour)",
    )
}

/// A gyro-bias σ (`positive`: at least [`SIGMA_MIN`]) or random walk (at least 0): at
/// most [`BIAS_SIGMA_MAX_RAD_S`].
fn bias_uncertainty(field: &'static str, v: f64, positive: bool) -> Result<(), ParamError> {
    let lo = if positive { SIGMA_MIN } else { 0.0 };
    check(
        field,
        v,
        v >= lo && v <= BIAS_SIGMA_MAX_RAD_S,
        if positive {
            "[1e-9, 1] rad/s (57 deg/s is beyond any gyro's bias; much larger bias variances \
             cancel the 2-state heading variance to 0 in f32)"
        } else {
            "[0, 1] rad/s/sqrt(s) (57 deg/s in a second is beyond any gyro's drift; much \
             larger bias variances cancel the 2-state heading variance to 0 in f32)"
        },
    )
}

fn round_samples(t: f64, dt: f64) -> usize {
    let n = libm::round(t / dt);
    if n < 1.0 {
        1
    } else {
        n as usize
    }
}

impl Params {
    /// Check every field for the nominal sample period `dt_s` (s), the checks of
    /// [`Params::coefficients`] (and so of `Estimator::new`) without the conversion.
    ///
    /// Besides each parameter's meaning (a gain in `[0, 1)`, a window of at least two
    /// samples, ...), the bounds keep the arithmetic finite in both precisions: they are
    /// derived for `f32` (the narrower) at every supported sample period,
    /// [`SAMPLE_PERIOD_MIN_S`]..=1 s (1 Hz to 100 kHz):
    ///
    /// * a σ-like parameter (noise, initial σ, floor) lies in [`SIGMA_MIN`]..=[`SIGMA_MAX`]
    ///   and a variance-like one in [`VARIANCE_MIN`]..=[`VARIANCE_MAX`] (1e±18): the Kalman
    ///   updates multiply two variances (`P Hᵀ H P / S`, `K R Kᵀ`), and a product of two
    ///   values of 1e±18 (1e±36) is still a normal `f32` (1.2e−38 to 3.4e38);
    /// * a white-noise density `N` lies in [`DENSITY_MIN`]..=[`DENSITY_MAX`]: the per-sample
    ///   variance `N²/Δt` is then inside the variance range at every supported period;
    /// * a time constant, hold or gap threshold is at most [`TIME_CONSTANT_MAX_S`] (an hour):
    ///   physically nothing in the cascade remembers that long (the gyro drifts), and the
    ///   process noise over one step that long stays inside the variance range;
    /// * a gyro bias limit, bias σ or random walk is at most [`BIAS_SIGMA_MAX_RAD_S`]
    ///   (1 rad/s, 57 °/s: beyond any gyro's bias); far larger bias variances make the
    ///   2-state heading prediction cancel to a zero yaw variance in `f32` (found by
    ///   fuzzing at 1e3 rad/s), and a bias limit of 4e3 rad/s let the diverging Paper bias
    ///   estimate drive the first-order tilt step to a zero roll σ (property test).
    ///
    /// Parameters that are only compared (thresholds, gates, ranges) may be huge: in `f32`
    /// they become infinity, which means "never" as intended.
    pub fn validate(&self, dt_s: f64) -> Result<(), ParamError> {
        check(
            "sample_period_s",
            dt_s,
            dt_s.is_finite() && (SAMPLE_PERIOD_MIN_S..=1.0).contains(&dt_s),
            "[1e-5, 1] s (1 Hz to 100 kHz: the rates the bounds below are derived for)",
        )?;
        // A build without the full tilt covariance keeps only the structured form: exact
        // propagation, a unit state, no R-07 term (the paper mode needs the feature).
        #[cfg(not(feature = "full-covariance"))]
        {
            check(
                "tilt_propagation",
                0.0,
                self.tilt_propagation == TiltPropagation::Exact,
                "\"exact\" in a build without the `full-covariance` feature",
            )?;
            check(
                "normalize_tilt",
                0.0,
                self.normalize_tilt,
                "true in a build without the `full-covariance` feature",
            )?;
            check(
                "tilt_bias_uncertainty",
                1.0,
                !self.tilt_bias_uncertainty,
                "false in a build without the `full-covariance` feature",
            )?;
        }
        check(
            "gravity_m_s2",
            self.gravity_m_s2,
            self.gravity_m_s2.is_finite() && (1.0..=30.0).contains(&self.gravity_m_s2),
            "[1, 30] m/s^2",
        )?;
        density(
            "gyro_noise_density_rad_s_sqrt_hz",
            self.gyro_noise_density_rad_s_sqrt_hz,
        )?;
        density(
            "accel_noise_density_m_s2_sqrt_hz",
            self.accel_noise_density_m_s2_sqrt_hz,
        )?;
        check(
            "tilt_init_var",
            self.tilt_init_var,
            (VARIANCE_MIN..=10.0).contains(&self.tilt_init_var),
            "[1e-18, 10] (a variance of a unit vector's component; below 1e-18 its products \
             underflow in f32)",
        )?;
        check(
            "ka0",
            self.ka0,
            self.ka0.is_finite() && (0.0..1.0).contains(&self.ka0),
            "[0, 1)",
        )?;
        check(
            "innovation_average_samples",
            self.innovation_average_samples as f64,
            (1..=INNOVATION_CAPACITY).contains(&self.innovation_average_samples),
            "1..=16",
        )?;
        check(
            "tilt_accel_inflation_m2_s4",
            self.tilt_accel_inflation_m2_s4,
            (0.0..=VARIANCE_MAX).contains(&self.tilt_accel_inflation_m2_s4),
            "[0, 1e18] (m/s^2)^2 (a variance: its products must stay finite in f32)",
        )?;
        check(
            "accel_lowpass_s",
            self.accel_lowpass_s,
            self.accel_lowpass_s == 0.0
                || (self.accel_lowpass_s >= dt_s && self.accel_lowpass_s <= TIME_CONSTANT_MAX_S),
            "0 (off) or [sample_period_s, 3600 s] (shorter puts the pole past Nyquist; \
             the gyro-carried reading drifts long before an hour)",
        )?;
        check(
            "gyro_scale_uncertainty",
            self.gyro_scale_uncertainty,
            (0.0..=1.0).contains(&self.gyro_scale_uncertainty),
            "[0, 1] (a relative scale error: 1 = 100 %, beyond which the gyro says nothing)",
        )?;
        check(
            "tilt_bias_horizon_s",
            self.tilt_bias_horizon_s,
            (0.0..=TIME_CONSTANT_MAX_S).contains(&self.tilt_bias_horizon_s),
            "[0, 3600] s (a memory of the tilt filter; (T db)^2 must stay a finite variance)",
        )?;
        check(
            "adaptive_noise_max_m2_s4",
            self.adaptive_noise_max_m2_s4,
            self.adaptive_noise_max_m2_s4 >= 0.0,
            ">= 0 (m/s^2)^2, infinity for unbounded",
        )?;
        check(
            "adaptive_noise_raw_weight",
            self.adaptive_noise_raw_weight,
            self.adaptive_noise_raw_weight > 0.0 && self.adaptive_noise_raw_weight <= 1.0,
            "(0, 1]",
        )?;
        positive("detector_window_s", self.detector_window_s)?;
        check(
            "detector_window_s",
            self.detector_window_s,
            self.detector_window_s <= 10.0,
            "(0, 10] s",
        )?;
        match self.detector_threshold {
            DetectorThreshold::Auto { margin_m_s2 } => check(
                "detector_threshold.margin_m_s2",
                margin_m_s2,
                (0.0..=SIGMA_MAX).contains(&margin_m_s2),
                "[0, 1e9] m/s^2 (the threshold is squared: it must stay finite in f32)",
            )?,
            DetectorThreshold::Fixed { threshold_m_s2 } => check(
                "detector_threshold.threshold_m_s2",
                threshold_m_s2,
                threshold_m_s2 > 0.0 && threshold_m_s2 <= SIGMA_MAX,
                "(0, 1e9] m/s^2 (the threshold is squared: it must stay finite in f32)",
            )?,
        }
        time_span("detector_hold_s", self.detector_hold_s)?;
        check(
            "bias_correlation_time_s",
            self.bias_correlation_time_s,
            self.bias_correlation_time_s >= dt_s,
            ">= sample_period_s (infinity for a random walk; a shorter correlation is white \
             noise, not a bias, and 1/tau must stay finite)",
        )?;
        bias_uncertainty(
            "bias_random_walk_rad_s_sqrt_s",
            self.bias_random_walk_rad_s_sqrt_s,
            false,
        )?;
        bias_uncertainty("bias_init_sigma_rad_s", self.bias_init_sigma_rad_s, true)?;
        check(
            "bias_limit_rad_s",
            self.bias_limit_rad_s,
            self.bias_limit_rad_s > 0.0 && self.bias_limit_rad_s <= BIAS_SIGMA_MAX_RAD_S,
            "(0, 1] rad/s (57 deg/s: beyond any gyro's bias; the tilt step integrates the \
             rate minus the bias, and the first-order step grows P1 by (|w - b| dt)^2)",
        )?;
        positive("bias_window_s", self.bias_window_s)?;
        check(
            "bias_window_s",
            self.bias_window_s,
            self.bias_window_s >= 2.0 * dt_s && self.bias_window_s <= 60.0,
            "[2 sample periods, 60 s]",
        )?;
        positive(
            "bias_window_max_rotation_rad",
            self.bias_window_max_rotation_rad,
        )?;
        sigma_or_zero("bias_noise_floor_m_s2", self.bias_noise_floor_m_s2)?;
        check(
            "bias_accel_inflation_m2_s4",
            self.bias_accel_inflation_m2_s4,
            (0.0..=VARIANCE_MAX).contains(&self.bias_accel_inflation_m2_s4)
                || self.bias_accel_inflation_m2_s4 == f64::INFINITY,
            "[0, 1e18] (m/s^2)^2, or infinity to skip (a variance: its products must stay \
             finite in f32)",
        )?;
        check(
            "bias_innovation_gate",
            self.bias_innovation_gate,
            self.bias_innovation_gate > 0.0,
            "> 0 (infinity disables)",
        )?;
        threshold("rest_gyro_threshold_rad_s", self.rest_gyro_threshold_rad_s)?;
        threshold("rest_accel_threshold_m_s2", self.rest_accel_threshold_m_s2)?;
        positive("rest_min_s", self.rest_min_s)?;
        time_span("rest_min_s", self.rest_min_s)?;
        sigma_or_zero("rest_noise_floor_rad_s", self.rest_noise_floor_rad_s)?;
        sigma("gnss_velocity_noise_m_s", self.gnss_velocity_noise_m_s)?;
        positive("gnss_min_speed_m_s", self.gnss_min_speed_m_s)?;
        check(
            "gnss_min_speed_m_s",
            self.gnss_min_speed_m_s,
            self.gnss_min_speed_m_s >= self.gnss_velocity_noise_m_s,
            ">= gnss_velocity_noise_m_s (below it the course's sigma exceeds 1 rad, and \
             (sigma_v/v)^2 overflows f32 as v goes to 0)",
        )?;
        non_negative("yaw_rate_threshold_rad_s", self.yaw_rate_threshold_rad_s)?;
        check(
            "gnss_deweight_factor",
            self.gnss_deweight_factor,
            (1.0..=DEWEIGHT_MAX).contains(&self.gnss_deweight_factor),
            "[1, 1e6] (a variance factor: 1e6 is a sigma 1000 times larger, beyond which the \
             fix says nothing; the de-weighted variance must stay finite in f32)",
        )?;
        bias_uncertainty(
            "heading_bias_init_sigma_rad_s",
            self.heading_bias_init_sigma_rad_s,
            true,
        )?;
        bias_uncertainty(
            "heading_bias_random_walk_rad_s_sqrt_s",
            self.heading_bias_random_walk_rad_s_sqrt_s,
            false,
        )?;
        check(
            "gnss_latency_s",
            self.gnss_latency_s,
            self.gnss_latency_s.is_finite() && (0.0..=1.0).contains(&self.gnss_latency_s),
            "[0, 1] s",
        )?;
        check(
            "heading_init_fixes",
            self.heading_init_fixes as f64,
            (1..=16).contains(&self.heading_init_fixes),
            "1..=16",
        )?;
        check(
            "accel_match_interval_s",
            self.accel_match_interval_s,
            (0.2..=1.5).contains(&self.accel_match_interval_s),
            "[0.2, 1.5] s",
        )?;
        non_negative("accel_match_min_m_s2", self.accel_match_min_m_s2)?;
        sigma("accel_match_noise_m_s2", self.accel_match_noise_m_s2)?;
        check(
            "mount_yaw_deg",
            self.mount_yaw_deg,
            self.mount_yaw_deg.abs() <= 180.0,
            "[-180, 180] deg",
        )?;
        check(
            "mount_yaw_sigma_deg",
            self.mount_yaw_sigma_deg,
            (1e-6..=180.0).contains(&self.mount_yaw_sigma_deg),
            "[1e-6, 180] deg (half a turn is no prior at all; its variance in rad^2 must \
             stay >= 1e-18 for f32)",
        )?;
        check(
            "max_gap_s",
            self.max_gap_s,
            self.max_gap_s > 1.5 * dt_s && self.max_gap_s <= TIME_CONSTANT_MAX_S,
            "(1.5 x sample_period_s, 3600 s] (a step up to it is integrated: over longer \
             steps the gyro says nothing, and the step's process noise overflows f32)",
        )?;
        check(
            "gyro_range_dps",
            self.gyro_range_dps,
            (self.gyro_range_dps > 0.0 && self.gyro_range_dps <= GYRO_RANGE_MAX_DPS)
                || self.gyro_range_dps == f64::INFINITY,
            "(0, 1e6] deg/s, or infinity to disable (a saturated step opens the tilt \
             variance by (range x step)^2, which must stay finite in f32 up to max_gap_s)",
        )?;
        check(
            "accel_range_g",
            self.accel_range_g,
            self.accel_range_g > 0.0,
            "> 0 g (infinity disables)",
        )?;
        sigma_or_zero("accel_bias_sigma_m_s2", self.accel_bias_sigma_m_s2)?;
        check(
            "bias_motion_window_s",
            self.bias_motion_window_s,
            self.bias_motion_window_s == 0.0
                || (self.bias_motion_window_s >= 2.0 * dt_s && self.bias_motion_window_s <= 600.0),
            "0 (off) or [2 sample periods, 600 s]",
        )?;
        check(
            "bias_gnss_window_s",
            self.bias_gnss_window_s,
            self.bias_gnss_window_s == 0.0
                || (self.bias_gnss_window_s >= 1.0 && self.bias_gnss_window_s <= 600.0),
            "0 (off) or [1 s, 600 s] (a half must span several GNSS fixes)",
        )?;
        check(
            "accel_vibration_lowpass_s",
            self.accel_vibration_lowpass_s,
            self.accel_vibration_lowpass_s == 0.0
                || (self.accel_vibration_lowpass_s >= dt_s
                    && self.accel_vibration_lowpass_s <= TIME_CONSTANT_MAX_S),
            "0 (off) or [sample_period_s, 3600 s] (shorter puts the pole past Nyquist; \
             the gyro-carried reading drifts long before an hour)",
        )?;
        Ok(())
    }

    /// Validate every field ([`Params::validate`]) and convert for the nominal sample
    /// period `dt_s`.
    pub fn coefficients<T: Real>(&self, dt_s: f64) -> Result<Coefficients<T>, ParamError> {
        self.validate(dt_s)?;
        let sigma_a = self.accel_noise_density_m_s2_sqrt_hz / libm::sqrt(dt_s);
        let tau = match self.detector_threshold {
            DetectorThreshold::Auto { margin_m_s2 } => margin_m_s2 + sigma_a,
            DetectorThreshold::Fixed { threshold_m_s2 } => threshold_m_s2,
        };
        let det_samples = round_samples(self.detector_window_s, dt_s);
        let block = det_samples.div_ceil(DETECTOR_CAPACITY);
        let blocks = round_samples(det_samples as f64, block as f64).min(DETECTOR_CAPACITY);
        let t = T::from_f64;
        Ok(Coefficients {
            dt: t(dt_s),
            g: t(self.gravity_m_s2),
            gyro_psd: t(
                self.gyro_noise_density_rad_s_sqrt_hz * self.gyro_noise_density_rad_s_sqrt_hz
            ),
            gyro_var: t(self.gyro_noise_density_rad_s_sqrt_hz
                * self.gyro_noise_density_rad_s_sqrt_hz
                / dt_s),
            accel_var: t(sigma_a * sigma_a),
            detector_threshold: t(tau),
            detector_block: block,
            detector_blocks: blocks,
            detector_hold_s: self.detector_hold_s,
            bias_window_samples: round_samples(self.bias_window_s, dt_s),
            bias_rw_psd: t(self.bias_random_walk_rad_s_sqrt_s * self.bias_random_walk_rad_s_sqrt_s),
            bias_inv_tau: t(if self.bias_correlation_time_s.is_infinite() {
                0.0
            } else {
                1.0 / self.bias_correlation_time_s
            }),
            bias_init_var: t(self.bias_init_sigma_rad_s * self.bias_init_sigma_rad_s),
            bias_max_rotation: t(self.bias_window_max_rotation_rad),
            bias_floor_var: t(self.bias_noise_floor_m_s2 * self.bias_noise_floor_m_s2),
            bias_accel_inflation: t(self.bias_accel_inflation_m2_s4),
            bias_limit: t(self.bias_limit_rad_s),
            bias_gate: t(self.bias_innovation_gate),
            rest_gyro_threshold: t(self.rest_gyro_threshold_rad_s),
            rest_accel_threshold: t(self.rest_accel_threshold_m_s2),
            rest_min_s: t(self.rest_min_s),
            rest_floor_var: t(self.rest_noise_floor_rad_s * self.rest_noise_floor_rad_s),
            gnss_vel_var: t(self.gnss_velocity_noise_m_s * self.gnss_velocity_noise_m_s),
            gnss_min_speed: t(self.gnss_min_speed_m_s),
            yaw_rate_threshold: t(self.yaw_rate_threshold_rad_s),
            gnss_deweight: t(self.gnss_deweight_factor),
            heading_bias_init_var: t(
                self.heading_bias_init_sigma_rad_s * self.heading_bias_init_sigma_rad_s
            ),
            heading_bias_rw_psd: t(self.heading_bias_random_walk_rad_s_sqrt_s
                * self.heading_bias_random_walk_rad_s_sqrt_s),
            ka0: t(self.ka0),
            tilt_init_var: t(self.tilt_init_var),
            adaptive_noise_max: t(self.adaptive_noise_max_m2_s4),
            accel_lowpass_s: t(self.accel_lowpass_s),
            tilt_bias_horizon_s: t(self.tilt_bias_horizon_s),
            accel_lowpass_ba: butterworth(self.accel_lowpass_s, dt_s).map(t),
            accel_lowpass_noise_gain: t(butterworth_noise_gain(self.accel_lowpass_s, dt_s)),
            accel_vibration_s: t(self.accel_vibration_lowpass_s),
            bias_motion_window_samples: if self.bias_motion_window_s > 0.0 {
                round_samples(self.bias_motion_window_s, dt_s)
            } else {
                0
            },
            accel_vibration_ba: butterworth(self.accel_vibration_lowpass_s, dt_s).map(t),
            accel_vibration_noise_gain: t(butterworth_noise_gain(
                self.accel_vibration_lowpass_s,
                dt_s,
            )),
            gyro_scale_var: t(self.gyro_scale_uncertainty * self.gyro_scale_uncertainty),
            tilt_accel_inflation: t(self.tilt_accel_inflation_m2_s4),
            innovation_average: self.innovation_average_samples,
            max_gap_s: self.max_gap_s,
            gyro_range: t(self.gyro_range_dps * DEG),
            accel_range: t(self.accel_range_g * self.gravity_m_s2),
            accel_bias_tilt_var: t((self.accel_bias_sigma_m_s2 / self.gravity_m_s2)
                * (self.accel_bias_sigma_m_s2 / self.gravity_m_s2)),
        })
    }
}

/// Second-order Butterworth low-pass `[b0, a1, a2]` (`b1 = 2 b0`, `b2 = b0`, `a0 = 1`)
/// for the time constant `tau_s` at the period `dt_s`: cut-off `f_c = √2/(2π τ)`, bilinear
/// transform with pre-warping, `c = tan(π f_c Δt)`. `[1, 0, 0]` (pass-through) for `τ = 0`.
pub fn butterworth(tau_s: f64, dt_s: f64) -> [f64; 3] {
    if tau_s <= 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let fc = core::f64::consts::SQRT_2 / (2.0 * core::f64::consts::PI * tau_s);
    // tan as sin/cos: the two are linked anyway, tan would add 0.8 KB on a Cortex-M
    let arg = core::f64::consts::PI * fc * dt_s;
    let c = libm::sin(arg) / libm::cos(arg);
    let d = c * c + core::f64::consts::SQRT_2 * c + 1.0;
    [
        c * c / d,
        2.0 * (c * c - 1.0) / d,
        (1.0 - core::f64::consts::SQRT_2 * c + c * c) / d,
    ]
}

/// `Σ h_k²` of the impulse response of [`butterworth`]: the factor by which the
/// filter scales the variance of white noise. Closed form through the discrete Lyapunov
/// equation of the transposed direct form II, `s' = F s + G x`, `y = s₁ + b0 x`, with
/// `F = [[−a1, 1], [−a2, 0]]`, `G = [b1 − a1 b0, b2 − a2 b0]`: `Σ h² = b0² + X₁₁` where
/// `X = F X Fᵀ + G Gᵀ`.
pub fn butterworth_noise_gain(tau_s: f64, dt_s: f64) -> f64 {
    let [b0, a1, a2] = butterworth(tau_s, dt_s);
    if tau_s <= 0.0 {
        return 1.0;
    }
    let (p, q) = (-a1, -a2);
    let (g1, g2) = (2.0 * b0 - a1 * b0, b0 - a2 * b0);
    // X₁₂ = (p q X₁₁ + g1 g2)/(1 − q), X₂₂ = q² X₁₁ + g2², substituted into the X₁₁ row
    let lhs = 1.0 - p * p - q * q - 2.0 * p * p * q / (1.0 - q);
    let x11 = (g1 * g1 + g2 * g2 + 2.0 * p * g1 * g2 / (1.0 - q)) / lhs;
    b0 * b0 + x11
}

#[cfg(test)]
mod tests {

    /// GIVEN a build without the `full-covariance` feature (the firmware), WHEN the
    /// parameters need the full tilt covariance (the paper mode, first-order propagation,
    /// no normalisation, the R-07 term), THEN they are rejected by name; the defaults pass.
    #[cfg(not(feature = "full-covariance"))]
    #[test]
    fn a_build_without_the_full_covariance_takes_only_the_structured_form() {
        assert!(Params::default().validate(0.01).is_ok());
        let e = Params::paper()
            .validate(0.01)
            .expect_err("the paper mode needs the feature");
        assert!([
            "tilt_propagation",
            "normalize_tilt",
            "tilt_bias_uncertainty"
        ]
        .contains(&e.field));
        for (p, field) in [
            (
                Params {
                    tilt_propagation: TiltPropagation::FirstOrder,
                    ..Params::default()
                },
                "tilt_propagation",
            ),
            (
                Params {
                    normalize_tilt: false,
                    ..Params::default()
                },
                "normalize_tilt",
            ),
            (
                Params {
                    tilt_bias_uncertainty: true,
                    ..Params::default()
                },
                "tilt_bias_uncertainty",
            ),
        ] {
            assert_eq!(p.validate(0.01).map_err(|e| e.field), Err(field));
        }
    }

    // the closed form equals the sum of the squared impulse response
    #[test]
    fn butterworth_noise_gain_is_the_impulse_response_energy() {
        for (tau, dt) in [
            (2.0, 0.01),
            (2.0, 0.0035),
            (0.5, 0.01),
            (0.05, 0.01),
            (10.0, 0.005),
        ] {
            let [b0, a1, a2] = super::butterworth(tau, dt);
            let (mut s1, mut s2, mut sum) = (0.0, 0.0, 0.0);
            for k in 0..((60.0 * tau / dt) as usize).max(1000) {
                let x = if k == 0 { 1.0 } else { 0.0 };
                let y = b0 * x + s1;
                s1 = 2.0 * b0 * x - a1 * y + s2;
                s2 = b0 * x - a2 * y;
                sum += y * y;
            }
            let g = super::butterworth_noise_gain(tau, dt);
            // (the closed form cancels terms near 1 for long time constants: 1e-7 relative)
            assert!(
                (g - sum).abs() < 1e-6 * sum,
                "tau {tau} dt {dt}: {g} vs {sum}"
            );
        }
        assert_eq!(super::butterworth_noise_gain(0.0, 0.01), 1.0);
    }

    use super::*;
    use std::string::ToString;

    #[test]
    fn defaults_match_spec_table() {
        let c: Coefficients<f64> = Params::default()
            .coefficients(0.01)
            .unwrap_or_else(|e| panic!("{e}"));
        // σ_a = 300 µg/√Hz / √0.01 s = 0.0294 m/s² (SCENARIO.md §5.1)
        assert!((c.accel_var.sqrt() - 0.02942).abs() < 1e-4);
        // σ_g = 0.01 °/s/√Hz / √0.01 s = 0.1 °/s
        assert!((c.gyro_var.sqrt().to_degrees() - 0.1).abs() < 1e-9);
        // τ_a = 0.05 + σ_a
        assert!((c.detector_threshold - 0.0794).abs() < 1e-3);
        assert_eq!(c.detector_block * c.detector_blocks, 25);
        assert_eq!(c.bias_window_samples, 100);
        assert_eq!(c.bias_inv_tau, 0.0);
    }

    #[test]
    fn long_detector_windows_use_blocks() {
        let p = Params {
            detector_window_s: 0.25,
            ..Params::default()
        };
        let c: Coefficients<f64> = p.coefficients(0.001).unwrap_or_else(|e| panic!("{e}"));
        assert!(c.detector_blocks <= DETECTOR_CAPACITY);
        let n = c.detector_block * c.detector_blocks;
        assert!((248..=252).contains(&n), "{n}");
    }

    #[test]
    fn errors_name_the_field() {
        let p = Params {
            ka0: 1.5,
            ..Params::default()
        };
        let e = p.coefficients::<f64>(0.01).err();
        assert_eq!(e.map(|e| e.field), Some("ka0"));
        let e = Params::default().coefficients::<f64>(-1.0).err();
        assert_eq!(e.map(|e| e.field), Some("sample_period_s"));
        let p = Params {
            max_gap_s: 0.01,
            ..Params::default()
        };
        let e = p.coefficients::<f64>(0.01).err();
        assert!(e.is_some_and(|e| e.to_string().contains("max_gap_s")));
        // a low-pass shorter than a sample would put the Butterworth pole past Nyquist
        for (field, p) in [
            (
                "accel_lowpass_s",
                Params {
                    accel_lowpass_s: 0.001,
                    ..Params::default()
                },
            ),
            (
                "tilt_bias_horizon_s",
                Params {
                    tilt_bias_horizon_s: -1.0,
                    ..Params::default()
                },
            ),
            (
                "gyro_scale_uncertainty",
                Params {
                    gyro_scale_uncertainty: f64::NAN,
                    ..Params::default()
                },
            ),
        ] {
            let e = p.coefficients::<f64>(0.01).err();
            assert_eq!(e.map(|e| e.field), Some(field));
        }
        let off = Params {
            accel_lowpass_s: 0.0,
            ..Params::default()
        };
        assert!(off.coefficients::<f64>(0.01).is_ok());
    }

    // Huge and tiny values whose squares or products leave f32, and times beyond an hour,
    // are rejected by `validate` (and so by `coefficients`) with the parameter, its value
    // and the allowed range in the message.
    #[test]
    fn huge_and_tiny_values_are_rejected_with_the_range() {
        let d = Params::default;
        let cases: [(&str, Params, &str); 25] = [
            (
                "gyro_noise_density_rad_s_sqrt_hz",
                Params {
                    gyro_noise_density_rad_s_sqrt_hz: 1e30,
                    ..d()
                },
                "[1e-9, 1e6] per sqrt(Hz)",
            ),
            (
                "gyro_noise_density_rad_s_sqrt_hz",
                Params {
                    gyro_noise_density_rad_s_sqrt_hz: 1e-300,
                    ..d()
                },
                "[1e-9, 1e6] per sqrt(Hz)",
            ),
            (
                "accel_noise_density_m_s2_sqrt_hz",
                Params {
                    accel_noise_density_m_s2_sqrt_hz: 1e300,
                    ..d()
                },
                "N^2/dt",
            ),
            (
                "tilt_init_var",
                Params {
                    tilt_init_var: 1e-30,
                    ..d()
                },
                "[1e-18, 10]",
            ),
            (
                "gyro_scale_uncertainty",
                Params {
                    gyro_scale_uncertainty: 2.0,
                    ..d()
                },
                "[0, 1]",
            ),
            (
                "tilt_bias_horizon_s",
                Params {
                    tilt_bias_horizon_s: 1e5,
                    ..d()
                },
                "[0, 3600] s",
            ),
            (
                "tilt_accel_inflation_m2_s4",
                Params {
                    tilt_accel_inflation_m2_s4: 1e20,
                    ..d()
                },
                "[0, 1e18]",
            ),
            (
                "accel_lowpass_s",
                Params {
                    accel_lowpass_s: 1e4,
                    ..d()
                },
                "3600 s",
            ),
            (
                "accel_vibration_lowpass_s",
                Params {
                    accel_vibration_lowpass_s: 1e300,
                    ..d()
                },
                "3600 s",
            ),
            (
                "detector_threshold.margin_m_s2",
                Params {
                    detector_threshold: DetectorThreshold::Auto { margin_m_s2: 1e20 },
                    ..d()
                },
                "[0, 1e9]",
            ),
            (
                "detector_threshold.threshold_m_s2",
                Params {
                    detector_threshold: DetectorThreshold::Fixed {
                        threshold_m_s2: 1e20,
                    },
                    ..d()
                },
                "(0, 1e9]",
            ),
            (
                "detector_hold_s",
                Params {
                    detector_hold_s: 1e6,
                    ..d()
                },
                "[0, 3600] s",
            ),
            (
                "bias_correlation_time_s",
                Params {
                    bias_correlation_time_s: 1e-300,
                    ..d()
                },
                ">= sample_period_s",
            ),
            (
                "bias_random_walk_rad_s_sqrt_s",
                Params {
                    bias_random_walk_rad_s_sqrt_s: 1e3,
                    ..d()
                },
                "[0, 1] rad/s/sqrt(s)",
            ),
            (
                "bias_init_sigma_rad_s",
                Params {
                    bias_init_sigma_rad_s: 1e-20,
                    ..d()
                },
                "[1e-9, 1] rad/s",
            ),
            (
                "heading_bias_init_sigma_rad_s",
                Params {
                    heading_bias_init_sigma_rad_s: 1e3,
                    ..d()
                },
                "2-state heading",
            ),
            (
                "bias_accel_inflation_m2_s4",
                Params {
                    bias_accel_inflation_m2_s4: 1e300,
                    ..d()
                },
                "or infinity",
            ),
            (
                "rest_accel_threshold_m_s2",
                Params {
                    rest_accel_threshold_m_s2: 1e30,
                    ..d()
                },
                "(0, 1e9]",
            ),
            (
                "rest_min_s",
                Params {
                    rest_min_s: 1e5,
                    ..d()
                },
                "[0, 3600] s",
            ),
            (
                "gnss_velocity_noise_m_s",
                Params {
                    gnss_velocity_noise_m_s: 1e-12,
                    ..d()
                },
                "[1e-9, 1e9]",
            ),
            (
                "gnss_min_speed_m_s",
                Params {
                    gnss_min_speed_m_s: 0.01,
                    ..d()
                },
                ">= gnss_velocity_noise_m_s",
            ),
            (
                "gnss_deweight_factor",
                Params {
                    gnss_deweight_factor: 1e10,
                    ..d()
                },
                "[1, 1e6]",
            ),
            (
                "max_gap_s",
                Params {
                    max_gap_s: 1e13,
                    ..d()
                },
                "3600 s]",
            ),
            (
                "gyro_range_dps",
                Params {
                    gyro_range_dps: 1e300,
                    ..d()
                },
                "or infinity",
            ),
            (
                "bias_limit_rad_s",
                Params {
                    bias_limit_rad_s: 4202.7,
                    ..d()
                },
                "(0, 1] rad/s",
            ),
        ];
        for (field, p, allowed) in cases {
            let e = p.validate(0.01).err();
            assert_eq!(e.map(|e| e.field), Some(field), "{p:?}");
            let msg = e.map(|e| e.to_string()).unwrap_or_default();
            assert!(
                msg.starts_with(&std::format!("parameter `{field}` = "))
                    && msg.contains("is out of range: allowed")
                    && msg.contains(allowed),
                "{msg}"
            );
            assert_eq!(p.coefficients::<f32>(0.01).err(), e);
        }
        // the message shows the value
        let e = Params {
            max_gap_s: 1e13,
            ..d()
        }
        .validate(0.01)
        .err();
        assert!(e.is_some_and(|e| e.to_string().contains("= 10000000000000 ")));
        // the sample period: 1 Hz to 100 kHz
        for dt in [1e-6, 2.0, f64::NAN] {
            assert_eq!(
                d().validate(dt).err().map(|e| e.field),
                Some("sample_period_s")
            );
        }
        // the bounds themselves and the values that mean "off" are accepted
        let edge = Params {
            gyro_noise_density_rad_s_sqrt_hz: DENSITY_MAX,
            accel_noise_density_m_s2_sqrt_hz: DENSITY_MIN,
            tilt_init_var: VARIANCE_MIN,
            gyro_scale_uncertainty: 1.0,
            tilt_bias_horizon_s: TIME_CONSTANT_MAX_S,
            tilt_accel_inflation_m2_s4: VARIANCE_MAX,
            bias_correlation_time_s: f64::INFINITY,
            bias_random_walk_rad_s_sqrt_s: BIAS_SIGMA_MAX_RAD_S,
            heading_bias_init_sigma_rad_s: BIAS_SIGMA_MAX_RAD_S,
            bias_accel_inflation_m2_s4: f64::INFINITY,
            gnss_velocity_noise_m_s: 2.0,
            gnss_deweight_factor: DEWEIGHT_MAX,
            max_gap_s: TIME_CONSTANT_MAX_S,
            gyro_range_dps: GYRO_RANGE_MAX_DPS,
            adaptive_noise_max_m2_s4: f64::INFINITY,
            ..d()
        };
        assert_eq!(edge.validate(SAMPLE_PERIOD_MIN_S), Ok(()));
        assert_eq!(edge.validate(0.1), Ok(()));
        // (the paper mode needs the full tilt covariance)
        let modes = [
            Some(Params::default()),
            cfg!(feature = "full-covariance").then(Params::paper),
        ];
        for p in modes.into_iter().flatten() {
            for dt in [SAMPLE_PERIOD_MIN_S, 0.001, 0.01, 0.1] {
                assert_eq!(p.validate(dt), Ok(()), "{dt}");
            }
        }
    }
}
