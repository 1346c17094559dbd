"""Estimator.state() pickles: exact round trips (the restored estimator goes on bit for bit),
clear ValueErrors for bytes that are not a state of this build, copy/deepcopy, and a trip
through another process."""

import concurrent.futures
import copy
import multiprocessing
import pickle
import sys
from pathlib import Path

import numpy as np
import pytest

import cascade_ahrs as ca

HERE = str(Path(__file__).resolve().parent)
if HERE not in sys.path:
    # state_worker must be importable by name, also in the spawned process below (which
    # starts with this process's sys.path)
    sys.path.insert(0, HERE)
import state_worker  # noqa: E402

N_BEFORE = 6000  # 60 s of gis-drive-seed1: heading initialised, heading aid running
N_AFTER = 1000


@pytest.fixture(scope="module")
def rec(gis):
    return ca.read_recording(gis)


def split(rec):
    """The rows before the save and the 1000 after it, each with its GNSS fixes."""
    t, gyr, acc, gt, gv = rec["t"], rec["gyr"], rec["acc"], rec["gnss_t"], rec["gnss_vel"]
    j = int(np.searchsorted(gt, t[N_BEFORE - 1], side="right"))
    end = N_BEFORE + N_AFTER
    before = (t[:N_BEFORE], gyr[:N_BEFORE], acc[:N_BEFORE], gt[:j], gv[:j])
    after = (t[N_BEFORE:end], gyr[N_BEFORE:end], acc[N_BEFORE:end], gt[j:], gv[j:])
    return before, after


def mid_run(rec, precision):
    before, after = split(rec)
    e = ca.Estimator(dt=rec["dt"], precision=precision)
    state_worker.run(e, *before)
    assert e.counters()["gnss_used"] > 100 and e.yaw_sigma_rad() < 0.01, e.counters()
    return e, after


@pytest.mark.parametrize("precision", ["f64", "f32"])
def test_pickle_round_trip_goes_on_bit_for_bit(rec, precision):
    e, after = mid_run(rec, precision)
    s = e.state()
    raw = s.to_bytes()
    for protocol in range(2, pickle.HIGHEST_PROTOCOL + 1):
        back = pickle.loads(pickle.dumps(s, protocol=protocol))
        assert isinstance(back, ca.EstimatorState) and back.precision == precision
        assert back.to_bytes() == raw, protocol
    blob = pickle.dumps(s)
    # compact: the state's own bytes (the 128-sample heading-aid ring is most of them)
    # and little more
    assert len(raw) < (7500 if precision == "f64" else 5000), len(raw)
    assert len(blob) < len(raw) + 256, (len(blob), len(raw))
    print(f"{precision}: to_bytes {len(raw)} B, pickle {len(blob)} B")

    restored = ca.Estimator(dt=rec["dt"], precision=precision)
    restored.set_state(pickle.loads(blob))
    want = state_worker.run(e, *after)
    got = state_worker.run(restored, *after)
    assert got.shape == (N_AFTER, 16)
    assert got.tobytes() == want.tobytes()  # bit-identical, NaNs included
    assert restored.state().to_bytes() == e.state().to_bytes()
    assert restored.counters() == e.counters()


def test_copy_and_deepcopy(rec):
    e, after = mid_run(rec, "f64")
    s = e.state()
    for c in (copy.copy(s), copy.deepcopy(s), copy.deepcopy({"a": [s]})["a"][0]):
        assert isinstance(c, ca.EstimatorState) and c is not s
        assert c.to_bytes() == s.to_bytes()
    c = copy.deepcopy(s)
    e.update_imu(after[0][0], after[1][0], after[2][0])  # the estimator moves on
    assert c.to_bytes() == s.to_bytes() != e.state().to_bytes()


def test_unpickling_garbage_raises_value_error(rec):
    s = ca.Estimator(dt=rec["dt"]).state()
    raw = s.to_bytes()
    blob = pickle.dumps(s)
    assert blob.count(raw) == 1
    with pytest.raises(ValueError, match="not a saved cascade_ahrs estimator state"):
        pickle.loads(blob.replace(raw, bytes(len(raw))))  # same length: a valid pickle
    with pytest.raises(ValueError, match="not a saved cascade_ahrs estimator state"):
        ca.EstimatorState.from_bytes(b"garbage")
    with pytest.raises(ValueError, match="corrupt or truncated"):
        ca.EstimatorState.from_bytes(raw[:-7])
    with pytest.raises(ValueError, match=r"corrupt \(3 bytes after its end\)"):
        ca.EstimatorState.from_bytes(raw + b"abc")
    with pytest.raises(ValueError, match="precision tag 3"):
        ca.EstimatorState.from_bytes(raw[:5] + b"\x03" + raw[6:])
    version = raw[4]  # the format version byte after the 4-byte tag
    other = (version + 1) % 256
    with pytest.raises(
        ValueError, match=f"format version {other}: this cascade_ahrs reads version {version}"
    ):
        pickle.loads(blob.replace(raw, raw[:4] + bytes([other]) + raw[5:]))
    with pytest.raises(TypeError):
        ca.EstimatorState.from_bytes("a str")


def test_mismatched_precision_raises_value_error(rec):
    f32 = ca.Estimator(dt=rec["dt"], precision="f32").state()
    f64 = ca.Estimator(dt=rec["dt"]).state()
    back = pickle.loads(pickle.dumps(f32))
    assert back.precision == "f32"
    with pytest.raises(ValueError, match="this estimator state is f32, the estimator f64"):
        ca.Estimator(dt=rec["dt"]).set_state(back)
    with pytest.raises(ValueError, match="this estimator state is f64, the estimator f32"):
        ca.Estimator(dt=rec["dt"], precision="f32").set_state(pickle.loads(pickle.dumps(f64)))
    # the precision byte flipped: the f32 body does not read as an f64 state
    raw = f32.to_bytes()
    with pytest.raises(ValueError, match="f64 estimator state: its layout .* not this build's f64"):
        ca.EstimatorState.from_bytes(raw[:5] + b"\x08" + raw[6:])


def test_pickle_across_a_process_boundary(rec):
    e, after = mid_run(rec, "f64")
    s = e.state()
    # spawn: a fresh interpreter, so the state really travels as its pickle
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        job = pool.submit(state_worker.continue_run, s, rec["dt"], "f64", *after)
        got, got_state = job.result(timeout=120)
    want = state_worker.run(e, *after)
    assert got.tobytes() == want.tobytes()
    assert isinstance(got_state, ca.EstimatorState)
    assert got_state.to_bytes() == e.state().to_bytes()
