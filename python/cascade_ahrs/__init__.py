"""cascade-ahrs from Python: the cascade of three Kalman filters (roll, pitch, heading, gyro
bias from gyro, accelerometer and GNSS velocity), with the units and names of the CSV columns.

Everything here calls the Rust crate ``cascade-ahrs-pipeline``, the same code as the
``cascade-ahrs`` command line, so ``run_batch`` equals ``cascade-ahrs run`` bit for bit and
``evaluate`` returns the records of ``cascade-ahrs eval --json``.

Units: time s, angular rate rad/s, specific force m/s^2, velocity m/s NED; sensor frame FRD
(x forward, y right, z down). Outputs of ``run_batch`` are in the estimate CSV's units
(angles in deg, rates in deg/s).
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

from . import _native

__all__ = [
    "Params",
    "Estimator",
    "EstimatorState",
    "run_batch",
    "read_recording",
    "evaluate",
    "find_recordings",
    "ESTIMATE_COLUMNS",
]

#: Columns of the estimate CSV (``cascade-ahrs run --out``), the keys of ``run_batch``.
ESTIMATE_COLUMNS: List[str] = _native.ESTIMATE_HEADER.split(",")

_PARAM_DOCS: Dict[str, str] = dict(_native._Params.entries())


class Params:
    """The estimator parameters: one attribute per key of the parameter file of
    ``cascade-ahrs params`` (same names, SI units in the name, same defaults).

    ``Params(mode="recommended", **values)``: the defaults of ``mode`` (``"recommended"`` or
    ``"paper"``) with ``values`` applied. Every change is validated with the messages of
    the command line (``ValueError``). ``Params.keys()`` lists the keys with their meaning.
    """

    __slots__ = ("_p",)

    def __init__(self, mode: str = "recommended", **values: Any) -> None:
        object.__setattr__(self, "_p", _native._Params(mode))
        if values:
            self._p.update(values)

    @classmethod
    def _wrap(cls, native: Any) -> "Params":
        p = cls.__new__(cls)
        object.__setattr__(p, "_p", native)
        return p

    @classmethod
    def from_toml(cls, path: Union[str, os.PathLike], mode: str = "recommended") -> "Params":
        """Read a parameter file (as ``--params FILE``) onto the defaults of ``mode``."""
        return cls._wrap(_native._Params.from_toml(os.fspath(path), mode))

    @classmethod
    def from_toml_text(cls, text: str, mode: str = "recommended") -> "Params":
        """Parse parameter-file text onto the defaults of ``mode``."""
        return cls._wrap(_native._Params.from_toml_text(text, mode))

    @staticmethod
    def keys() -> Dict[str, str]:
        """Every parameter key with its meaning and unit, in the parameter file's order."""
        return dict(_PARAM_DOCS)

    @property
    def mode(self) -> str:
        """The mode whose defaults the parameters start from."""
        return self._p.mode()

    def to_toml(self) -> str:
        """The parameter file of these values (read back by ``from_toml`` / ``--params``)."""
        return self._p.to_toml()

    def to_dict(self) -> Dict[str, Any]:
        """Every parameter as ``{key: value}`` (float, int, bool or str)."""
        return {k: self._p.get(k) for k in _PARAM_DOCS}

    def update(self, **values: Any) -> None:
        """Set several parameters at once (validated together; unchanged on error)."""
        self._p.update(values)

    def copy(self) -> "Params":
        return Params._wrap(self._p.copy())

    def __getattr__(self, key: str) -> Any:
        if key.startswith("_"):
            raise AttributeError(key)
        if key not in _PARAM_DOCS:
            raise AttributeError(f"unknown parameter `{key}`")
        return self._p.get(key)

    def __setattr__(self, key: str, value: Any) -> None:
        self._p.set(key, value)

    def __dir__(self) -> List[str]:
        return sorted(set(super().__dir__()) | set(_PARAM_DOCS))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Params) and self._p.equals(other._p)

    def __repr__(self) -> str:
        return f"Params(mode={self.mode!r}, ...{len(_PARAM_DOCS)} parameters)"

    def __reduce__(self):
        return (Params.from_toml_text, (self.to_toml(), self.mode))


def _params(params: Optional[Params]) -> Any:
    if params is None:
        return _native._Params("recommended")
    if not isinstance(params, Params):
        raise TypeError(f"params must be a cascade_ahrs.Params, not {type(params).__name__}")
    return params._p


class EstimatorState:
    """The whole state of an :class:`Estimator` (from ``Estimator.state()``), to restore with
    ``Estimator.set_state()`` on an estimator of the same precision and parameters.

    It pickles (also across processes: ``multiprocessing``, ``concurrent.futures``, Dask) and
    ``copy.deepcopy`` copies it. The pickle holds :meth:`to_bytes`: a header (format
    version, precision, layout check) and the Rust ``State`` in postcard, about 5 kB in f64
    and 3 kB in f32. It restores only in a cascade_ahrs whose state has the same format; the
    parameters are not part of it.
    """

    __slots__ = ("_s",)

    def __init__(self, native: Any) -> None:
        self._s = native

    @property
    def precision(self) -> str:
        """``"f64"`` or ``"f32"``: the precision of the estimator it came from."""
        return self._s.precision()

    def to_bytes(self) -> bytes:
        """The serialised state (what the pickle holds): restore with :meth:`from_bytes`."""
        return self._s.to_bytes()

    @classmethod
    def from_bytes(cls, data: bytes) -> "EstimatorState":
        """The state of :meth:`to_bytes`'s bytes. ValueError when they are not a state, are
        corrupt or truncated, or come from a cascade_ahrs of another state format."""
        return cls(_native._State.from_bytes(bytes(data)))

    def __reduce__(self):
        return (EstimatorState, (self._s,))

    def __copy__(self) -> "EstimatorState":
        return EstimatorState(self._s.__copy__())

    def __deepcopy__(self, memo: Dict[int, Any]) -> "EstimatorState":
        return EstimatorState(self._s.__deepcopy__(memo))


class Estimator:
    """One cascade estimator, fed sample by sample.

    ``Estimator(params=None, dt=0.01, precision="f64")``: ``dt`` is the nominal IMU period
    [s] (it sets the per-sample noise and the windows; each step uses its own timestamps);
    ``precision`` ``"f64"`` or ``"f32"`` (the firmware's arithmetic).
    """

    __slots__ = ("_e", "_params", "_dt")

    def __init__(self, params: Optional[Params] = None, dt: float = 0.01, precision: str = "f64") -> None:
        self._params = params.copy() if params is not None else Params()
        self._dt = float(dt)
        self._e = _native._Estimator(_params(self._params), self._dt, precision)

    @property
    def precision(self) -> str:
        return self._e.precision()

    def update_imu(self, t: float, gyr, acc) -> int:
        """One IMU sample: time [s], gyro [rad/s] (3), specific force [m/s^2] (3), sensor
        frame. Returns the flags of the sample (the ``flags`` column)."""
        return self._e.update_imu(float(t), [float(v) for v in gyr], [float(v) for v in acc])

    def update_gnss(self, t: float, vel_ned) -> str:
        """One GNSS velocity fix: time [s], NED velocity [m/s] (3). Returns ``"used"``,
        ``"initialised"`` or ``"rejected: <reason>"``."""
        return self._e.update_gnss(float(t), [float(v) for v in vel_ned])

    def reset(self) -> None:
        """Back to the state right after construction."""
        self._e.reset()

    def roll_rad(self) -> float:
        return self._e.roll_rad()

    def pitch_rad(self) -> float:
        return self._e.pitch_rad()

    def yaw_rad(self) -> float:
        return self._e.yaw_rad()

    def roll_pitch_with_sigma_rad(self):
        """``((roll, pitch), (sigma_roll, sigma_pitch))`` [rad]."""
        return self._e.roll_pitch_with_sigma_rad()

    def yaw_sigma_rad(self) -> float:
        return self._e.yaw_sigma_rad()

    def mount_yaw_rad(self) -> Tuple[float, float]:
        """Course-to-heading offset (mount yaw, leeway, crab) and its 1 sigma, rad."""
        return self._e.mount_yaw_rad()

    def quaternion(self) -> np.ndarray:
        """Sensor-to-NED attitude quaternion ``[w, x, y, z]``."""
        return np.array(self._e.quaternion())

    def down_sensor(self) -> np.ndarray:
        """The down vector in the sensor frame (the ``grav_*`` columns) [1]."""
        return np.array(self._e.down_sensor())

    def gyro_bias_rad_s(self) -> np.ndarray:
        return np.array(self._e.gyro_bias_rad_s())

    def gyro_bias_sigma_rad_s(self) -> np.ndarray:
        return np.array(self._e.gyro_bias_sigma_rad_s())

    def external_accel_m_s2(self) -> np.ndarray:
        return np.array(self._e.external_accel_m_s2())

    def flags(self) -> int:
        return self._e.flags()

    def tilt_covariance(self) -> np.ndarray:
        return np.array(self._e.tilt_covariance())

    def gyro_bias_covariance(self) -> np.ndarray:
        """[(rad/s)^2]"""
        return np.array(self._e.gyro_bias_covariance())

    def adaptive_noise_m2_s4(self) -> float:
        return self._e.adaptive_noise_m2_s4()

    def counters(self) -> Dict[str, int]:
        """Running totals (counts): IMU samples used and skipped (also per reason:
        ``skipped_non_finite``, ``skipped_zero_accel``, ``skipped_non_increasing_time``),
        gaps, GNSS fixes used and rejected, bias updates (applied, windows skipped, gated),
        rest updates, saturated samples, tilt re-openings, acceleration-matching heading
        updates and heading re-initialisations."""
        return self._e.counters()

    def set_gyro_bias(self, bias_rad_s, sigma_rad_s: float) -> None:
        self._e.set_gyro_bias([float(v) for v in bias_rad_s], float(sigma_rad_s))

    def state(self) -> EstimatorState:
        """A copy of the whole state."""
        return EstimatorState(self._e.state())

    def set_state(self, state: EstimatorState) -> None:
        """Restore a state saved with :meth:`state` (or unpickled). ValueError when it is of
        the other precision."""
        self._e.set_state(state._s)


def _f64(a, shape1: Optional[int], name: str) -> np.ndarray:
    # no copy for C-contiguous float64 input
    x = np.ascontiguousarray(a, dtype=np.float64)
    if shape1 is None:
        if x.ndim != 1:
            raise ValueError(f"{name} must be one-dimensional, got shape {x.shape}")
    elif x.ndim != 2 or x.shape[1] != shape1:
        raise ValueError(f"{name} must be N x {shape1}, got shape {x.shape}")
    return x


def run_batch(
    t,
    gyr,
    acc,
    gnss_t=None,
    gnss_vel=None,
    params: Optional[Params] = None,
    precision: str = "f64",
    dt: Optional[float] = None,
) -> Dict[str, np.ndarray]:
    """Run the estimator over whole arrays, as ``cascade-ahrs run`` does over a file.

    - ``t`` [s] (N), ``gyr`` [rad/s] (N x 3), ``acc`` [m/s^2] (N x 3), sensor frame;
    - ``gnss_t`` [s] (M) and ``gnss_vel`` [m/s NED] (M x 3), optional: each fix is applied
      right after the first IMU sample at or after its time;
    - ``dt``: nominal IMU period [s]; default the median step of the first 1000 stamps
      (``cascade-ahrs run`` takes ``1 / rates_hz.imu`` of ``meta.json`` where given:
      ``read_recording(...)["dt"]``).

    Returns the estimate CSV's columns (``t_s``, ``roll_deg``, ... ``acc_ext_z_m_s2``,
    ``mount_yaw_deg``, ``mount_yaw_sigma_deg``, ``flags``) as arrays of N rows, plus
    ``quat_wxyz`` (N x 4, sensor to NED). ``mount_yaw_deg`` [deg] is the estimated yaw of
    the IMU relative to the direction of travel (heading - GNSS course; the prior
    ``params.mount_yaw_deg`` until the heading aid has estimated it), ``mount_yaw_sigma_deg``
    [deg] its 1-sigma. The GIL is
    released while the estimator runs; C-contiguous float64 input is not copied. The values
    are those ``cascade-ahrs run`` writes before its 9-digit formatting.
    """
    t = _f64(t, None, "t")
    gyr = _f64(gyr, 3, "gyr")
    acc = _f64(acc, 3, "acc")
    if (gnss_t is None) != (gnss_vel is None):
        raise ValueError("give both gnss_t and gnss_vel, or neither")
    if gnss_t is not None:
        gnss_t = _f64(gnss_t, None, "gnss_t")
        gnss_vel = _f64(gnss_vel, 3, "gnss_vel")
    return _native.run_batch(t, gyr, acc, gnss_t, gnss_vel, _params(params), dt, precision)


def read_recording(
    path: Union[str, os.PathLike],
    mount: Optional[str] = None,
    format: Optional[str] = None,
    gnss: Optional[Union[str, os.PathLike]] = None,
) -> Dict[str, Any]:
    """Read a recording folder (``imu.csv``, ``gnss.csv``, ``truth.csv``, ``meta.json``;
    plain or ``.csv.gz``) or a log file (``.ulg``, ``.ubx``, ``.nmea``) as the command line
    does.

    Returns ``t`` [s] (N), ``gyr`` [rad/s] (N x 3), ``acc`` [m/s^2] (N x 3) after the
    ``mount`` preset (``identity``, ``z_up_to_frd``, ``flu_to_frd``, ``rfu_to_frd``), and
    where present ``gnss_t`` [s], ``gnss_vel`` [m/s NED] (M x 3), ``truth_t`` [s],
    ``truth_q`` (sensor to NED ``[w, x, y, z]``, NaN where absent), ``truth_bgyr``
    [rad/s]; also ``name``, ``dt`` (nominal IMU period [s]), ``frd`` (sensor frame is FRD)
    and ``reference`` (what the truth is, for logs scored against an onboard estimate).
    ``format``: ``recording``, ``ulog``, ``ubx`` or ``nmea`` when the extension does not
    tell; ``gnss``: a separate GNSS file.
    """
    return _native.read_recording(
        os.fspath(path), mount, format, None if gnss is None else os.fspath(gnss)
    )


def evaluate(
    recording: Union[str, os.PathLike, Mapping[str, Any], List[Union[str, os.PathLike]]],
    params: Optional[Params] = None,
    mount: Optional[str] = None,
    est: Optional[Union[str, os.PathLike]] = None,
) -> Union[Dict[str, Any], List[Dict[str, Any]]]:
    """Score the estimator against the truth: the metrics of ``cascade-ahrs eval --json``.

    ``recording``: a recording folder or log file (one record, a dict), a folder holding
    recordings or a list of paths (a list of records, scored in parallel on all cores), or a
    dict of arrays as ``read_recording`` returns (``t``, ``gyr``, ``acc``, ``truth_t``,
    ``truth_q``, optional ``gnss_t``/``gnss_vel``, ``truth_bgyr``, ``dt``, ``frd``,
    ``name``; no fault window or mount yaw from ``meta.json``: give the path for those).
    ``est``: score this estimate CSV instead of running the estimator (one recording).
    """
    p = _params(params)
    if isinstance(recording, Mapping):
        r = recording
        if "truth_t" not in r or "truth_q" not in r:
            raise ValueError(f"{r.get('name', '<dict>')}: no truth (truth_t, truth_q) to score against")
        g_t = r.get("gnss_t")
        g_v = r.get("gnss_vel")
        bg = r.get("truth_bgyr")
        return json.loads(
            _native.evaluate_arrays(
                str(r.get("name", "<dict>")),
                _f64(r["t"], None, "t"),
                _f64(r["gyr"], 3, "gyr"),
                _f64(r["acc"], 3, "acc"),
                None if g_t is None else _f64(g_t, None, "gnss_t"),
                None if g_v is None else _f64(g_v, 3, "gnss_vel"),
                _f64(r["truth_t"], None, "truth_t"),
                _f64(r["truth_q"], 4, "truth_q"),
                None if bg is None else _f64(bg, 3, "truth_bgyr"),
                r.get("dt"),
                bool(r.get("frd", True)),
                p,
            )
        )
    single = isinstance(recording, (str, os.PathLike))
    paths = [os.fspath(recording)] if single else [os.fspath(x) for x in recording]
    records = json.loads(
        _native.evaluate_paths(paths, p, mount, None if est is None else os.fspath(est))
    )
    if single and len(records) == 1 and _is_one_recording(paths[0]):
        return records[0]
    return records


def find_recordings(*paths: Union[str, os.PathLike]) -> List[str]:
    """The recordings that ``cascade-ahrs eval PATH...`` scores, in its order: a folder
    holding recordings stands for each of them, a recording folder or log file for itself."""
    return _native.find_recordings([os.fspath(p) for p in paths])


def _is_one_recording(path: str) -> bool:
    return os.path.isfile(path) or any(
        os.path.exists(os.path.join(path, f)) for f in ("imu.csv", "imu.csv.gz")
    )
