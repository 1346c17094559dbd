import csv
import gzip
import json
import math
import pickle
import time
from pathlib import Path

import numpy as np
import pytest

import cascade_ahrs as ca


def read_estimate_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    cols = {}
    for i, name in enumerate(head):
        if name == "flags":
            cols[name] = np.array([int(r[i]) for r in body], dtype=np.uint32)
        else:
            cols[name] = np.array([float(r[i]) if r[i] != "" else math.nan for r in body])
    return cols


def as_written(x, digits):
    """The value the estimate CSV holds: C's %.{digits}g, as the Rust writer formats."""
    return np.array([float("%.*g" % (digits, v)) if math.isfinite(v) else v for v in x])


# --- Params ---------------------------------------------------------------------------


def test_params_match_the_parameter_file(cli):
    text = cli("params")
    keys = [line.split("=")[0].strip() for line in text.splitlines() if "=" in line and not line.startswith("#")]
    assert list(ca.Params.keys()) == keys
    p = ca.Params()
    assert p.to_toml().split("\n\n", 1)[1] == text.split("\n\n", 1)[1]
    paper = ca.Params("paper")
    assert paper.to_toml().split("\n\n", 1)[1] == cli("params", "--mode", "paper").split("\n\n", 1)[1]
    assert paper != p


def test_params_values_and_round_trip(tmp_path):
    p = ca.Params(ka0=0.2, ka_rule="reset_decay", heading_bias_state=False)
    assert p.ka0 == 0.2 and p.ka_rule == "reset_decay" and p.heading_bias_state is False
    p.detector_threshold_m_s2 = 0.3
    assert p.detector_threshold_m_s2 == 0.3
    p.bias_accel_inflation_m2_s4 = math.inf
    d = p.to_dict()
    assert set(d) == set(ca.Params.keys()) and d["ka0"] == 0.2
    f = tmp_path / "p.toml"
    f.write_text(p.to_toml())
    q = ca.Params.from_toml(f)
    assert q == p and q.to_dict() == d
    assert pickle.loads(pickle.dumps(p)) == p


def test_params_errors_are_the_cli_messages(tmp_path):
    with pytest.raises(ValueError, match="unknown parameter `colour`; known parameters: gravity_m_s2"):
        ca.Params(colour=1)
    with pytest.raises(ValueError, match=r"parameter `ka_rule`: unknown value \"sometimes\": allowed two_level reset_decay"):
        ca.Params(ka_rule="sometimes")
    with pytest.raises(ValueError, match=r"parameter `ka0` = 2 is out of range"):
        ca.Params(ka0=2.0)
    p = ca.Params()
    with pytest.raises(ValueError):
        p.ka0 = -1.0
    assert p.ka0 == ca.Params().ka0  # unchanged on error
    f = tmp_path / "bad.toml"
    f.write_text("ka0 = 0.2\n  colour = 1\n")
    with pytest.raises(ValueError, match=r"bad.toml:2:3: unknown parameter `colour`"):
        ca.Params.from_toml(f)


# --- Estimator ------------------------------------------------------------------------


def test_estimator_at_rest_and_state():
    e = ca.Estimator(dt=0.01)
    for k in range(300):
        flags = e.update_imu(k * 0.01, [0.0, 0.0, 0.0], [0.0, 0.0, -9.80665])
    assert isinstance(flags, int)
    assert abs(e.roll_rad()) < 1e-6 and abs(e.pitch_rad()) < 1e-6
    q = e.quaternion()
    assert q.shape == (4,) and abs(np.linalg.norm(q) - 1) < 1e-12
    (r, p), (sr, sp) = e.roll_pitch_with_sigma_rad()
    assert sr > 0 and sp > 0
    assert e.counters()["imu_used"] == 300
    s = e.state()
    e.update_imu(3.0, [0.5, 0.0, 0.0], [0.0, 3.0, -9.0])
    moved = e.roll_rad()
    e.set_state(s)
    assert abs(e.roll_rad()) < 1e-6 and moved != e.roll_rad()
    assert e.update_gnss(3.0, [10.0, 0.0, 0.0]) in ("used", "initialised") or e.update_gnss(3.0, [10.0, 0.0, 0.0]).startswith("rejected")
    with pytest.raises(ValueError, match="sample_period_s"):
        ca.Estimator(dt=0.0)
    f32 = ca.Estimator(precision="f32")
    with pytest.raises(ValueError):
        f32.set_state(s)


def test_estimator_counters_per_reason_and_mount_yaw():
    e = ca.Estimator(dt=0.01)
    e.update_imu(0.0, [0.0, 0.0, 0.0], [0.0, 0.0, -9.80665])
    e.update_imu(0.01, [float("nan"), 0.0, 0.0], [0.0, 0.0, -9.80665])
    e.update_imu(0.02, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    e.update_imu(0.0, [0.0, 0.0, 0.0], [0.0, 0.0, -9.80665])  # not after the last used
    c = e.counters()
    assert (c["skipped_non_finite"], c["skipped_zero_accel"], c["skipped_non_increasing_time"]) == (1, 1, 1)
    assert c["skipped"] == 3 and c["imu_used"] == 1
    assert c["accel_match_updates"] == 0 and c["heading_reinits"] == 0
    m, sm = e.mount_yaw_rad()
    assert m == 0.0 and sm > 0.0  # the prior: no mount yaw, its default sigma


def test_estimator_matches_run_batch(gis):
    r = ca.read_recording(gis)
    n = 3000
    out = ca.run_batch(r["t"][:n], r["gyr"][:n], r["acc"][:n], dt=r["dt"])
    e = ca.Estimator(dt=r["dt"])
    roll, quat = [], []
    for k in range(n):
        e.update_imu(r["t"][k], r["gyr"][k], r["acc"][k])
        roll.append(math.degrees(e.roll_pitch_with_sigma_rad()[0][0]))
        quat.append(e.quaternion())
    assert np.array_equal(np.array(roll), out["roll_deg"])
    assert np.max(np.abs(np.array(quat) - out["quat_wxyz"])) < 1e-14


# --- run_batch ------------------------------------------------------------------------


def test_run_batch_is_bit_exact_with_cli_run(cli, gis, tmp_path):
    est = tmp_path / "est.csv"
    cli("run", gis, "--out", est)
    want = read_estimate_csv(est)
    r = ca.read_recording(gis)
    got = ca.run_batch(r["t"], r["gyr"], r["acc"], r["gnss_t"], r["gnss_vel"], dt=r["dt"])
    assert list(got)[:-1] == ca.ESTIMATE_COLUMNS and got["quat_wxyz"].shape == (len(r["t"]), 4)
    worst = 0.0
    for name in ca.ESTIMATE_COLUMNS:
        if name == "flags":
            assert np.array_equal(got["flags"], want["flags"])
            continue
        g = as_written(got[name], 10 if name == "t_s" else 9)
        w = want[name]
        assert np.array_equal(np.isnan(g), np.isnan(w)), name
        fin = ~np.isnan(w)
        d = float(np.max(np.abs(g[fin] - w[fin]), initial=0.0))
        worst = max(worst, d)
    print(f"max |run_batch - run| over every column: {worst}")
    assert worst == 0.0


def test_run_batch_no_copy_inputs_and_f32(gis):
    r = ca.read_recording(gis)
    t, gyr, acc = r["t"][:5000], r["gyr"][:5000], r["acc"][:5000]
    a = ca.run_batch(t, gyr, acc, dt=0.01)
    b = ca.run_batch(list(t), gyr.tolist(), np.asfortranarray(acc), dt=0.01)  # converted
    assert all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)
    f = ca.run_batch(t, gyr, acc, dt=0.01, precision="f32")
    assert np.nanmax(np.abs(f["roll_deg"] - a["roll_deg"])) < 0.05
    with pytest.raises(ValueError, match="N x 3"):
        ca.run_batch(t, gyr[:, :2], acc)
    with pytest.raises(ValueError, match="rows"):
        ca.run_batch(t, gyr[:10], acc[:10])
    with pytest.raises(ValueError, match="both gnss_t and gnss_vel"):
        ca.run_batch(t, gyr, acc, gnss_t=t[:3])


def test_run_batch_speed(gis):
    r = ca.read_recording(gis)
    reps = 5
    t, gyr, acc = (np.concatenate([r[k]] * 1) for k in ("t", "gyr", "acc"))
    best = math.inf
    for _ in range(reps):
        t0 = time.perf_counter()
        ca.run_batch(t, gyr, acc, r["gnss_t"], r["gnss_vel"], dt=r["dt"])
        best = min(best, time.perf_counter() - t0)
    rate = len(t) / best
    print(f"run_batch f64, one thread: {rate / 1e6:.2f} M samples/s (best of {reps})")
    assert rate > 2e5  # a smoke bound: the figure itself is in the README


# --- read_recording / evaluate --------------------------------------------------------


def test_read_recording(gis):
    r = ca.read_recording(gis)
    n = len(r["t"])
    assert r["gyr"].shape == (n, 3) and r["acc"].shape == (n, 3) and r["dt"] == 0.01
    assert r["gnss_vel"].shape == (len(r["gnss_t"]), 3)
    assert r["truth_q"].shape == (len(r["truth_t"]), 4)
    with pytest.raises(ValueError, match="nothing-here"):
        ca.read_recording(gis.parent / "nothing-here")


def test_evaluate_equals_eval_json(cli, gis):
    want = json.loads(cli("eval", gis, "--json"))
    got = ca.evaluate(gis)
    assert isinstance(got, dict) and [got] == want
    both = ca.evaluate(gis.parent)
    assert both == json.loads(cli("eval", gis.parent, "--json"))
    p = ca.Params(ka0=0.2)
    assert ca.evaluate(gis, params=p)["inclination_rmse_deg"] != got["inclination_rmse_deg"]


def test_evaluate_dict(gis):
    r = ca.read_recording(gis)
    got = ca.evaluate(r)
    want = ca.evaluate(gis)
    for k in ("scored_samples", "inclination_rmse_deg", "roll_rmse_deg", "heading_rmse_deg"):
        assert got[k] == want[k], k
    del r["truth_q"]
    with pytest.raises(ValueError, match="no truth"):
        ca.evaluate(r)


# --- logs read directly (PX4 ULog) ------------------------------------------------------

ULOG = Path(__file__).resolve().parents[2] / "crates" / "io" / "tests" / "data" / "ulog" / "auav_x21_flight.ulg"


@pytest.mark.skipif(not ULOG.exists(), reason="no ULog fixture")
def test_ulog_read_run_batch_and_evaluate(cli, tmp_path):
    r = ca.read_recording(ULOG)
    assert r["reference"] == "px4-ekf2" and r["gyr"].shape == (len(r["t"]), 3)
    est = tmp_path / "est.csv"
    cli("run", ULOG, "--out", est)
    want = read_estimate_csv(est)
    got = ca.run_batch(r["t"], r["gyr"], r["acc"], r.get("gnss_t"), r.get("gnss_vel"), dt=r["dt"])
    for name in ("roll_deg", "pitch_deg", "yaw_deg", "bgyr_z_deg_s"):
        g, w = as_written(got[name], 9), want[name]
        assert np.array_equal(g, w, equal_nan=True), name
    assert np.array_equal(got["flags"], want["flags"])
    assert ca.evaluate(ULOG) == json.loads(cli("eval", ULOG, "--json"))[0]
