"""Property tests: malformed model files, logs and trajectories give one clean error line.

Every case is generated (hypothesis): metadata of every JSON type, state fields replaced by
any JSON value, arrays of other shapes, dtypes and values, .npy headers whose shape lies,
truncated and flipped bytes, CSV text. Each goes through the command line in this process
(``vqtam info`` / ``vqtam fit``) and must end with exit status 0 (the file is valid) or 2 with
one line naming the file, never an exception, and never allocate beyond the limit. A file
that loads must give a model as valid as a fitted one (finite predictions).
"""

from __future__ import annotations

import functools
import io
import json
import os
import tempfile
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import vqtam
from faults_helpers import ALLOCATION_LIMIT, assert_clean_error, run_cli
from log_records import make_log
from vqtam import TrajectoryModel
from vqtam.io import MAX_BYTES, read_trajectory
from vqtam.robot.files import read_log, write_log
from vqtam.robot.files.log import ReproductionLog

pytestmark = pytest.mark.kernels
#: VQTAM_FUZZ_EXAMPLES raises the count for a long local campaign (CI draws 40 per test)
SETTINGS = settings(
    max_examples=int(os.environ.get("VQTAM_FUZZ_EXAMPLES", "40")),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)

json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**12), 10**12)
    | st.floats(allow_nan=False)
    | st.text(max_size=8),
    lambda kids: (
        st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=6), kids, max_size=4)
    ),
    max_leaves=12,
)


@functools.cache
def _good_model() -> tuple[dict, dict]:
    """(metadata, arrays) of a small valid saved TrajectoryModel."""
    t = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    model = TrajectoryModel(memory=2, n_neurons=6, n_iter=60, random_state=0)
    model.fit(np.c_[np.sin(t), np.cos(2 * t)], cyclic=True)
    with tempfile.TemporaryDirectory() as d:
        model.save(f"{d}/m.npz")
        with np.load(f"{d}/m.npz") as npz:
            arrays = {k: npz[k] for k in npz.files}
    meta = json.loads(bytes(arrays.pop("__vqtam_meta__")).decode())
    return meta, arrays


def _write_npz(path, meta, arrays) -> None:
    blob = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    with open(path, "wb") as fh:
        np.savez(fh, __vqtam_meta__=blob, **arrays)


def _check_outcome(path, rc, err, peak):
    """A valid file (0) must give a usable model; an invalid one (2) one line naming it."""
    if rc == 0:
        model = vqtam.load(path)
        h = model.start_histories_[0]
        assert np.all(np.isfinite(model.rollout(h, 5)))
    else:
        assert_clean_error(rc, err, path, peak=peak)


def test_the_good_model_loads(tmp_path):
    meta, arrays = _good_model()
    _write_npz(tmp_path / "m.npz", meta, arrays)
    rc, out, err, _ = run_cli("info", tmp_path / "m.npz")
    assert rc == 0 and json.loads(out)["kind"] == "TrajectoryModel"


@SETTINGS
@given(meta=json_values)
def test_metadata_of_every_json_type(tmp_path, meta):
    path = tmp_path / "meta.npz"
    _write_npz(path, meta, _good_model()[1])
    _check_outcome(path, *_info(path))


def _info(path):
    rc, _, err, peak = run_cli("info", path)
    return rc, err, peak


def _paths(d, prefix=()):
    for k, v in d.items():
        yield (*prefix, k)
        if isinstance(v, dict):
            yield from _paths(v, (*prefix, k))


@SETTINGS
@given(data=st.data(), value=json_values)
def test_any_state_field_replaced_by_any_json(tmp_path, data, value):
    meta, arrays = _good_model()
    meta = json.loads(json.dumps(meta))
    keys = sorted(_paths(meta))
    key = data.draw(st.sampled_from(keys))
    node = meta
    for k in key[:-1]:
        node = node[k]
    node[key[-1]] = value
    path = tmp_path / "field.npz"
    _write_npz(path, meta, arrays)
    _check_outcome(path, *_info(path))


def _int_leaves():
    meta, _ = _good_model()
    return [
        k
        for k in sorted(_paths(meta))
        if _leaf(meta, k) is not None and type(_leaf(meta, k)) is int
    ]


def _leaf(meta, key):
    node = meta
    for k in key:
        node = node[k]
    return node


@pytest.mark.parametrize("bad", [0, -1])
def test_every_whole_number_field_at_zero_or_below_is_refused_or_harmless(tmp_path, bad):
    """The boundary the random test found once: ``lag_fitted = 0`` loaded and failed later."""
    meta0, arrays = _good_model()
    keys = _int_leaves()
    assert ("state", "lag_fitted") in keys and ("state", "memory") in keys
    for key in keys:
        meta = json.loads(json.dumps(meta0))
        node = meta
        for k in key[:-1]:
            node = node[k]
        node[key[-1]] = bad
        path = tmp_path / f"{'_'.join(map(str, key))}.npz"
        _write_npz(path, meta, arrays)
        _check_outcome(path, *_info(path))


arrays_any = st.one_of(
    st.builds(
        lambda shape, fill: np.full(shape, fill),
        st.lists(st.integers(0, 7), max_size=3).map(tuple),
        st.sampled_from([0.0, 1.0, -3.5, np.nan, np.inf, 1e308, 2]),
    ),
    st.builds(lambda n: np.arange(n, dtype=np.int8), st.integers(0, 5)),
    st.just(np.array(["a", "b"])),
    st.just(np.zeros(3, dtype=np.complex128)),
)


@SETTINGS
@given(data=st.data(), new=arrays_any)
def test_any_array_replaced(tmp_path, data, new):
    meta, arrays = _good_model()
    arrays = dict(arrays)
    name = data.draw(st.sampled_from(sorted(arrays)))
    arrays[name] = new
    path = tmp_path / "arr.npz"
    _write_npz(path, meta, arrays)
    _check_outcome(path, *_info(path))


def _npy_bytes(shape, descr="<f8", payload: bytes = b"") -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": descr, "fortran_order": False, "shape": tuple(shape)}
    )
    return buf.getvalue() + payload


shapes_that_lie = st.lists(st.integers(0, 10**9), min_size=1, max_size=3).map(tuple)


@SETTINGS
@given(shape=shapes_that_lie, member=st.sampled_from(["weights_in", "sequence_0", "meta"]))
def test_npz_member_whose_header_lies(tmp_path, shape, member):
    meta, arrays = _good_model()
    path = tmp_path / "lie.npz"
    _write_npz(path, meta, arrays)
    name = "__vqtam_meta__.npy" if member == "meta" else f"{member}.npy"
    real = np.load(path)[name[:-4]]
    fake = _npy_bytes(shape, real.dtype.str, real.tobytes())
    with zipfile.ZipFile(path) as zin:
        items = {i.filename: zin.read(i) for i in zin.infolist()}
    items[name] = fake
    with zipfile.ZipFile(path, "w") as zout:
        for k, v in items.items():
            zout.writestr(k, v)
    rc, err, peak = _info(path)
    if shape == real.shape:
        assert rc == 0
    else:
        assert_clean_error(rc, err, path, peak=peak)


@SETTINGS
@given(cut=st.floats(0, 1), flips=st.lists(st.integers(0, 10**6), max_size=4))
def test_truncated_or_flipped_model_files(tmp_path, cut, flips):
    meta, arrays = _good_model()
    path = tmp_path / "t.npz"
    _write_npz(path, meta, arrays)
    raw = bytearray(path.read_bytes())
    for f in flips:
        raw[f % len(raw)] ^= 0x5A
    raw = raw[: max(1, int(cut * len(raw)))] if cut < 1 else raw
    path.write_bytes(bytes(raw))
    _check_outcome(path, *_info(path))


def test_a_header_claiming_more_than_the_limit_allocates_nothing(tmp_path):
    path = tmp_path / "big.npy"
    side = int((MAX_BYTES // 8) ** 0.5) + 10
    path.write_bytes(_npy_bytes((side, side), payload=b"\0" * 80))
    rc, _, err, peak = run_cli("fit", path, "-o", tmp_path / "m.npz")
    line = assert_clean_error(rc, err, path, peak=peak)
    assert "MAX_BYTES" in line and peak < ALLOCATION_LIMIT


# ---------------------------------------------------------------------------- trajectories
csv_text = st.one_of(
    st.text(max_size=200),
    st.lists(
        st.lists(
            st.sampled_from(["1", "0.5", "-2e3", "nan", "inf", "1e400", "1j", "x", "", "1e308"]),
            min_size=1,
            max_size=3,
        ),
        max_size=6,
    ).map(lambda rows: "a,b\n" + "\n".join(",".join(r) for r in rows)),
)


@SETTINGS
@given(text=csv_text)
@example(text="0")  # headerless and too short: the "no header row" note made the error 2 lines
def test_csv_trajectories(tmp_path, text):
    path = tmp_path / "t.csv"
    path.write_text(text, encoding="utf-8")
    rc, _, err, peak = run_cli(
        "fit", path, "-o", tmp_path / "m.npz", "--n-neurons", 4, "--n-iter", 20
    )
    if rc != 0:
        assert_clean_error(rc, err, path, peak=peak)
    else:
        traj, _ = read_trajectory(path)
        assert np.all(np.isfinite(traj)) and np.max(np.abs(traj)) <= 1e150


@SETTINGS
@given(
    shape=st.lists(st.integers(0, 6), max_size=3).map(tuple),
    claim=st.none() | shapes_that_lie,
    descr=st.sampled_from(["<f8", "<i4", "|b1", "<c16", "|O", "<U3", "|V8"]),
    fill=st.sampled_from([0.5, np.nan, 1e300, -1e151]),
)
def test_npy_trajectories(tmp_path, shape, claim, descr, fill):
    path = tmp_path / "t.npy"
    kind = np.dtype(descr.replace("|O", "<f8"))
    try:
        with np.errstate(invalid="ignore"):
            data = np.full(shape, fill).astype(kind).tobytes()
    except (ValueError, TypeError):
        data = b"\0" * (int(np.prod(shape)) * kind.itemsize)
    path.write_bytes(_npy_bytes(claim if claim is not None else shape, descr, data))
    rc, _, err, peak = run_cli(
        "fit", path, "-o", tmp_path / "m.npz", "--n-neurons", 4, "--n-iter", 20
    )
    if rc != 0:
        assert_clean_error(rc, err, path, peak=peak)


@SETTINGS
@given(names=st.lists(st.sampled_from(["trajectory", "x", "y"]), max_size=3, unique=True))
def test_npz_trajectories(tmp_path, names):
    path = tmp_path / "t.npz"
    with open(path, "wb") as fh:
        np.savez(fh, **{n: np.zeros((5, 2)) + i for i, n in enumerate(names)})
    rc, _, err, peak = run_cli(
        "fit", path, "-o", tmp_path / "m.npz", "--n-neurons", 4, "--n-iter", 20
    )
    if "trajectory" in names or len(names) == 1:
        assert rc == 0, err
    else:
        assert_clean_error(rc, err, path, peak=peak)


# ---------------------------------------------------------------------------- logs
def _log(n=3, nj=2) -> ReproductionLog:
    return make_log(n, nj)


@SETTINGS
@given(
    key=st.sampled_from(
        ["n_joints", "stop_step", "stop_reason", "meta", "initial_history", "held_setpoint"]
    ),
    value=json_values,
)
@example(key="stop_step", value=float("inf"))  # once an OverflowError, found by CI
@example(key="stop_step", value=2.5)  # once truncated to 2 without a word
@example(key="stop_step", value=4)  # more steps than the log holds
@example(key="meta", value=["ab"])  # once read as {"a": "b"}
@example(key="held_setpoint", value=[1.0, 2.0, 3.0])  # three values for two joints
def test_csv_log_comment_fields(tmp_path, key, value):
    path = tmp_path / "log.csv"
    write_log(_log(), path)
    lines = path.read_text().splitlines()
    lines = [f"# {key}: {json.dumps(value)}" if ln.startswith(f"# {key}:") else ln for ln in lines]
    path.write_text("\n".join(lines) + "\n")
    try:
        log = read_log(path)
    except ValueError as exc:
        assert str(path) in str(exc) and "\n" not in str(exc)
    else:
        assert log.n_joints >= 1
        assert isinstance(log.stop_step, int) and -1 <= log.stop_step <= log.n_steps
        assert isinstance(log.meta, dict) and isinstance(log.stop_reason, str)
        assert log.held_setpoint.shape == (log.n_joints,)


def test_a_log_declaring_a_hundred_million_joints_is_refused_at_once(tmp_path):
    path = tmp_path / "log.csv"
    write_log(_log(), path)
    text = path.read_text().replace("# n_joints: 2", "# n_joints: 100000000")
    path.write_text(text)
    rc, _, err, peak = run_cli("plot", path)
    line = assert_clean_error(rc, err, path, peak=peak)
    assert "n_joints" in line


@SETTINGS
@given(meta=json_values)
def test_npz_log_metadata_of_every_json_type(tmp_path, meta):
    path = tmp_path / "log.npz"
    write_log(_log(), path)
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays["__vqtam_log_meta__"] = np.frombuffer(json.dumps(meta).encode(), np.uint8)
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)
    with pytest.raises(ValueError, match="log") as info:
        read_log(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)
