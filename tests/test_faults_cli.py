"""Faults of the command line and the library's entry points (docs/faults.md, "Files and
command line"): output paths, resources, lying models, values, modes, messages, extras.

Each test runs ``vqtam`` in this process and asserts the exit status, the one error line and
what it names; the boundary cases (a request that fits, a valid file) pass next to them.
"""

from __future__ import annotations

import ast
import json
import os
import stat
import sys
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

import vqtam
from faults_helpers import assert_clean_error, run_cli
from vqtam import VQTAM, TrajectoryModel, _extras, delay_embed, nrmse
from vqtam.cli import guards
from vqtam.io import save_model, write_trajectory

pytestmark = pytest.mark.kernels
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def traj(tmp_path):
    t = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    path = tmp_path / "in.csv"
    write_trajectory(path, np.c_[np.sin(t), np.cos(2 * t)])
    return path


@pytest.fixture
def model_file(tmp_path, traj):
    path = tmp_path / "m.npz"
    rc, _, err, _ = run_cli("fit", traj, "--cyclic", "-o", path, "--n-neurons", 6, "--n-iter", 60)
    assert rc == 0, err
    return path


FIT = ("--n-neurons", 6, "--n-iter", 60)


# ---------------------------------------------------------------------------- class 1
def test_fit_refuses_to_overwrite_its_input_directly_and_through_links(tmp_path, traj):
    before = traj.read_bytes()
    (tmp_path / "sym.csv").symlink_to(traj)
    os.link(traj, tmp_path / "hard.csv")
    for out in (traj, tmp_path / "sym.csv", tmp_path / "hard.csv"):
        rc, _, err, _ = run_cli("fit", traj, "-o", out, *FIT)
        assert "same file as the input" in assert_clean_error(rc, err, out, traj)
    assert traj.read_bytes() == before
    rc, _, err, _ = run_cli("fit", traj, "-o", tmp_path / "new.npz", *FIT)  # boundary: passes
    assert rc == 0, err


def test_rollout_refuses_its_model_and_initial_as_output(tmp_path, model_file, traj):
    before = model_file.read_bytes()
    rc, _, err, _ = run_cli("rollout", model_file, "-o", model_file)
    assert_clean_error(rc, err, model_file)
    rc, _, err, _ = run_cli("rollout", model_file, "--initial", traj, "-o", traj)
    assert_clean_error(rc, err, traj)
    assert model_file.read_bytes() == before
    rc, _, err, _ = run_cli("rollout", model_file, "-o", tmp_path / "r.csv")
    assert rc == 0, err


@pytest.mark.parametrize("verb", ["teach", "reproduce", "plot"])
def test_robot_verbs_refuse_an_input_as_output(tmp_path, traj, model_file, verb):
    argv = {
        "teach": ("teach", "--csv", traj, "-o", traj),
        "reproduce": ("reproduce", model_file, "-o", model_file),
        "plot": ("plot", traj, "-o", traj),
    }[verb]
    before = argv[-1].read_bytes()
    rc, _, err, _ = run_cli(*argv)
    assert "same file as the input" in assert_clean_error(rc, err, argv[-1])
    assert argv[-1].read_bytes() == before


@pytest.mark.parametrize("verb", ["fit", "rollout", "teach"])
def test_an_output_that_is_not_a_regular_file_is_refused_before_any_work(tmp_path, traj, verb):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    folder = tmp_path / "dir"
    folder.mkdir()
    for out in (Path("/dev/null"), fifo, folder):
        argv = {
            "fit": ("fit", traj, "-o", out, *FIT),
            "rollout": ("rollout", tmp_path / "absent.npz", "-o", out),
            "teach": ("teach", "--csv", traj, "-o", out),
        }[verb]
        rc, _, err, _ = run_cli(*argv)
        line = assert_clean_error(rc, err, out)
        assert "not a regular file" in line
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and folder.is_dir()


def test_two_outputs_of_one_verb_may_not_share_a_path(tmp_path):
    log = tmp_path / "log.csv"
    log.write_text("x\n")
    rc, _, err, _ = run_cli("plot", log, "-o", tmp_path / "a.png", "--states", tmp_path / "a.png")
    assert "--states" in assert_clean_error(rc, err, "a.png")


# ---------------------------------------------------------------------------- class 3
def _meta_arrays(path):
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    return json.loads(bytes(arrays.pop("__vqtam_meta__")).decode()), arrays


def _rewrite(path, meta, arrays):
    blob = np.frombuffer(json.dumps(meta).encode(), np.uint8)
    with open(path, "wb") as fh:
        np.savez(fh, __vqtam_meta__=blob, **arrays)


LIES = {
    "quantisation error NaN": lambda m, a: m["state"]["estimator"]["fitted"].update(
        quantization_error_=float("nan")
    ),
    "quantisation error -1": lambda m, a: m["state"]["estimator"]["fitted"].update(
        quantization_error_=-1.0
    ),
    "zero winner mask": lambda m, a: a.update(winner_mask=np.zeros_like(a["winner_mask"])),
    "NaN winner mask": lambda m, a: a.update(winner_mask=np.full_like(a["winner_mask"], np.nan)),
    "negative winner mask": lambda m, a: a.update(winner_mask=-a["winner_mask"]),
    "memory 2.7": lambda m, a: m["state"].update(memory=2.7),
    "memory true": lambda m, a: m["state"].update(memory=True),
    'cyclic "no"': lambda m, a: m["state"].update(cyclic="no"),
    "n_features_in_ 'abc'": lambda m, a: m["state"]["estimator"]["fitted"].update(
        n_features_in_="abc"
    ),
    "NaN weight": lambda m, a: a["weights_out"].__setitem__((0, 0), np.nan),
    "huge weight": lambda m, a: a["weights_in"].__setitem__((0, 0), 1e300),
    "n_neurons 1e6": lambda m, a: m["state"]["estimator"]["params"].update(n_neurons=10**6),
    "n_neurons [2, 2]": lambda m, a: m["state"]["estimator"]["params"].update(n_neurons=[2, 2]),
    "list as a name": lambda m, a: m["state"]["estimator"]["params"].update(neighborhood=[1]),
    "sequence of 0 rows": lambda m, a: a.update(sequence_0=np.zeros((0, 2))),
    "eta0 as a string": lambda m, a: m["state"]["estimator"]["params"].update(eta0="0.9"),
}


@pytest.mark.parametrize("lie", sorted(LIES))
def test_a_model_file_that_lies_is_refused_naming_the_file(tmp_path, model_file, lie):
    meta, arrays = _meta_arrays(model_file)
    LIES[lie](meta, arrays)
    bad = tmp_path / "lie.npz"
    _rewrite(bad, meta, arrays)
    for verb in ("info", "rollout"):
        argv = ("info", bad) if verb == "info" else ("rollout", bad, "-o", tmp_path / "r.csv")
        rc, _, err, peak = run_cli(*argv)
        line = assert_clean_error(rc, err, bad, peak=peak)
        assert "unhashable" not in line and "invalid literal" not in line
    assert not (tmp_path / "r.csv").exists()


def test_an_unchanged_rewrite_loads(tmp_path, model_file):
    meta, arrays = _meta_arrays(model_file)
    good = tmp_path / "same.npz"
    _rewrite(good, meta, arrays)
    back = vqtam.load(good)
    assert back.estimator_.quantization_error_ >= 0


def test_a_loaded_model_keeps_the_novelty_rule_on(tmp_path, model_file):
    """The NaN quantisation error would switch the novelty rule off; it is refused instead."""
    good = vqtam.load(model_file)
    assert np.isfinite(good.estimator_.quantization_error_)
    meta, arrays = _meta_arrays(model_file)
    LIES["quantisation error NaN"](meta, arrays)
    _rewrite(tmp_path / "nan.npz", meta, arrays)
    with pytest.raises(ValueError, match="quantization_error_.*finite"):
        vqtam.load(tmp_path / "nan.npz")


# ---------------------------------------------------------------------------- class 5
@pytest.mark.parametrize(
    "argv,flag",
    [
        (("fit", "TRAJ", "-o", "OUT", "--n-neurons", 10**7), "--n-neurons"),
        (("fit", "TRAJ", "-o", "OUT", "--n-iter", 10**9), "--n-iter"),
        (("rollout", "MODEL", "-o", "OUT", "--steps", 10**9), "--steps"),
        (("reproduce", "MODEL", "-o", "OUT", "--steps", 10**9), "--steps"),
        (
            ("reproduce", "MODEL", "-o", "OUT", "--plant", "dynamic", "--settle-time", 1e9),
            "--settle-time",
        ),
    ],
)
def test_requests_beyond_memory_are_refused_up_front(tmp_path, traj, model_file, argv, flag):
    out = tmp_path / "out.csv"
    subst = {"TRAJ": traj, "MODEL": model_file, "OUT": out}
    rc, _, err, peak = run_cli(*(subst.get(a, a) for a in argv))
    line = assert_clean_error(rc, err, flag, peak=peak)
    assert "memory" in line and "available" in line
    assert list(tmp_path.glob("out.csv*")) == []  # no log, no empty journal


def test_the_memory_estimate_has_its_boundary(monkeypatch):
    monkeypatch.setattr(guards, "available_memory", lambda: 1000)
    guards.check_memory(800, "--x 1", "why", "hint")  # 80 % fits
    with pytest.raises(Exception, match="--x 1 needs about 801 bytes"):
        guards.check_memory(801, "--x 1", "why", "hint")


def test_a_model_whose_lattice_cannot_fit_is_refused_before_it_is_built(model_file, monkeypatch):
    import vqtam.io

    assert vqtam.load(model_file)  # 6 neurons: 576 bytes of lattice table
    monkeypatch.setattr(vqtam.io.checks, "available_memory", lambda: 700)
    with pytest.raises(ValueError, match="a map of 6 neurons needs about"):
        vqtam.load(model_file)


def test_a_gif_rate_outside_the_format_is_refused(tmp_path):
    log = tmp_path / "log.csv"
    log.write_text("x\n")
    for fps in ("0.001", "1000", "nan"):
        rc, _, err, _ = run_cli("plot", log, "--gif", tmp_path / "a.gif", "--fps", fps)
        assert "--fps" in assert_clean_error(rc, err)


# ---------------------------------------------------------------------------- class 6
def test_huge_but_finite_inputs_are_refused_by_every_entry_point(tmp_path):
    t = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    X = np.c_[np.sin(t), np.cos(t)]
    for scale, ok in ((1e150, True), (1e308, False)):
        calls = {
            "TrajectoryModel.fit": lambda s=scale: TrajectoryModel(n_iter=50).fit(X * s),
            "VQTAM.fit": lambda s=scale: VQTAM(n_iter=50).fit(X * s, X[:, 0]),
            "delay_embed": lambda s=scale: delay_embed(X * s, 2),
        }
        for call in calls.values():
            if ok:
                call()
            else:
                with pytest.raises(ValueError, match=r"\|x\| <= 1e\+150"):
                    call()
    path = tmp_path / "huge.csv"
    path.write_text("a,b\n1e308,1\n2,3\n4,5\n")
    rc, _, err, _ = run_cli("fit", path, "-o", tmp_path / "m.npz", *FIT)
    assert_clean_error(rc, err, path)
    assert not (tmp_path / "m.npz").exists()


def test_a_model_fitted_near_the_range_limit_is_finite():
    t = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    X = np.c_[np.sin(t), np.cos(t)] * 1e150
    for output in ("winner", "llm", "ksom"):
        m = TrajectoryModel(n_neurons=6, n_iter=100, output=output, random_state=0).fit(X)
        assert np.all(np.isfinite(m.estimator_.weights_in_))
        assert np.all(np.isfinite(m.rollout(m.start_histories_[0], 5)))


def test_nrmse_of_huge_and_tiny_finite_data_is_finite_and_exact():
    rng = np.random.default_rng(0)
    d, r = rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    plain = nrmse(d, r)
    for scale in (1e200, 1e-200, 1e300):
        assert nrmse(d * scale, r * scale) == pytest.approx(plain * scale, rel=1e-12)
        assert nrmse(d * scale, r * scale, normalize="variance") == pytest.approx(
            nrmse(d, r, normalize="variance"), rel=1e-12
        )
    with pytest.raises(ValueError, match="float64 range"):
        nrmse([[1.7e308]], [[-1.7e308]])


def test_complex_input_is_refused_everywhere_with_the_parameter_name():
    t = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    X = np.c_[np.sin(t), np.cos(t)]
    Z = X + 1j
    model = TrajectoryModel(n_neurons=6, n_iter=50).fit(X)
    calls = [  # TrajectoryModel.fit's trajectories are scikit-learn's X
        ("X", lambda: TrajectoryModel(n_iter=50).fit(Z)),
        ("history", lambda: model.predict_next(Z[:2])),
        ("initial_history", lambda: model.rollout(Z[:2], 3)),
        ("y", lambda: delay_embed(Z, 2)),
        ("desired", lambda: nrmse(Z, X)),
        ("X", lambda: VQTAM(n_iter=50).fit(Z, X)),
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", np.exceptions.ComplexWarning)
        for name, call in calls:
            with pytest.raises(ValueError, match="complex") as info:
                call()
            assert name.split("_")[0] in str(info.value), (name, info.value)


# ---------------------------------------------------------------------------- class 8
@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_written_files_follow_the_umask_and_keep_an_existing_mode(tmp_path, traj, umask):
    old = os.umask(umask)
    try:
        out = tmp_path / f"t{umask:o}.csv"
        write_trajectory(out, np.zeros((3, 2)))
        assert stat.S_IMODE(os.stat(out).st_mode) == 0o666 & ~umask
        os.chmod(out, 0o640)
        write_trajectory(out, np.ones((3, 2)))
        assert stat.S_IMODE(os.stat(out).st_mode) == 0o640
        model = TrajectoryModel(n_neurons=4, n_iter=20).fit(
            np.zeros((5, 1)) + np.arange(5)[:, None]
        )
        save_model(model, tmp_path / "m.npz")
        assert stat.S_IMODE(os.stat(tmp_path / "m.npz").st_mode) == 0o666 & ~umask
    finally:
        os.umask(old)


def test_writing_through_a_symlink_replaces_its_target(tmp_path):
    target = tmp_path / "real.csv"
    write_trajectory(target, np.zeros((3, 2)))
    (tmp_path / "link.csv").symlink_to(target)
    write_trajectory(tmp_path / "link.csv", np.ones((3, 2)))
    assert (tmp_path / "link.csv").is_symlink()
    assert "1.0" in target.read_text()


# ---------------------------------------------------------------------------- class 9
BAD_CALLS = {
    "list as neighborhood": (
        lambda: VQTAM(neighborhood=["a"]).fit(np.ones((5, 1)), np.ones(5)),
        "neighborhood",
    ),
    "1-D X": (lambda: VQTAM().fit(np.ones(5), np.ones(5)), "X"),
    "3-D X": (lambda: VQTAM().fit(np.ones((5, 1, 1)), np.ones(5)), "X"),
    "string X": (lambda: VQTAM().fit("abc", np.ones(5)), "X"),
    "None y": (lambda: VQTAM().fit(np.ones((5, 1)), None), "y"),
    "rows differ": (lambda: VQTAM().fit(np.ones((5, 1)), np.ones(4)), "X and y"),
    "ragged X": (lambda: VQTAM().fit([[1, 2], [3]], [1, 2]), "X"),
    "NaN y": (lambda: VQTAM().fit(np.ones((5, 1)), [1, 2, np.nan, 4, 5]), "y"),
    "predict 1-D": (
        lambda: VQTAM(n_iter=10).fit(np.ones((5, 2)), np.ones(5)).predict([1, 2]),
        "X",
    ),
    "predict wrong width": (
        lambda: VQTAM(n_iter=10).fit(np.ones((5, 2)), np.ones(5)).predict(np.ones((2, 3))),
        "X",
    ),
    "memory 2.5": (lambda: TrajectoryModel(memory=2.5).fit(np.ones((5, 1))), "memory"),
}


@pytest.mark.parametrize("case", sorted(BAD_CALLS))
def test_every_error_names_the_parameter_in_one_line(case):
    call, name = BAD_CALLS[case]
    with pytest.raises((ValueError, TypeError)) as info:
        call()
    text = str(info.value)
    assert name in text and "\n" not in text
    for bare in ("unhashable type", "invalid literal for int()", "Expected 2D array, got"):
        assert not text.startswith(bare), text


def test_usage_errors_are_one_line(tmp_path):
    for argv in (("fit",), ("fit", "x.csv", "-o", "m.npz", "--memory", "two"), ("bogus",)):
        rc, _, err, _ = run_cli(*argv)
        assert_clean_error(rc, err, "--help")


# ---------------------------------------------------------------------------- issue 11
@pytest.mark.parametrize(
    "verb,extra,argv",
    [
        ("teach", "robot", ("--eight", "vertical_gerono", "-o", "e.csv")),
        ("reproduce", "robot", ("m.npz", "-o", "log.csv")),
        ("plot", "robot", ("log.csv",)),
        ("paper", "study", ("--quick", "--out", "rep")),
        ("bench-lfd", "lfd", ("--quick", "--out", "lrep")),
    ],
)
def test_a_verb_whose_extra_is_missing_says_how_to_install_it(
    tmp_path, monkeypatch, verb, extra, argv
):
    monkeypatch.chdir(tmp_path)
    gone = {name for name, _ in _extras.packages(extra)}
    real = _extras._installed
    monkeypatch.setattr(_extras, "_installed", lambda m: m not in gone and real(m))
    rc, _, err, _ = run_cli(verb, *argv)
    line = assert_clean_error(rc, err, f"pip install 'vqtam[{extra}]'")
    assert f"vqtam {verb}" in line
    assert list(tmp_path.iterdir()) == []


def test_a_package_missing_at_import_time_names_its_extra(monkeypatch, tmp_path, traj):
    """Past the up-front check (say, a package removed later): the ModuleNotFoundError of the
    import itself becomes the same one line."""
    monkeypatch.setattr(guards, "require", lambda *a: None)
    monkeypatch.setitem(sys.modules, "roboticstoolbox", None)
    monkeypatch.setitem(sys.modules, "roboticstoolbox.models", None)
    monkeypatch.setitem(sys.modules, "roboticstoolbox.models.DH", None)
    from vqtam.robot import kinematics

    monkeypatch.setattr(kinematics, "require", lambda *a: None, raising=False)
    monkeypatch.setattr(_extras, "_installed", lambda m: True)
    rc, _, err, _ = run_cli("teach", "--csv", traj, "-o", tmp_path / "o.csv")
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert "vqtam[robot]" in err or "6 joint angles" in err  # the CSV has 2 columns: refused


def test_importing_an_extra_package_without_it_names_the_command(monkeypatch):
    monkeypatch.setattr(_extras, "_installed", lambda m: m != "tqdm")
    monkeypatch.delitem(sys.modules, "vqtam.study", raising=False)
    with pytest.raises(ImportError, match=r"vqtam.study needs the 'study' extra \(tqdm"):
        import vqtam.study  # noqa: F401
    monkeypatch.delitem(sys.modules, "vqtam.study", raising=False)


def test_the_extras_in_pyproject_bring_every_package_the_code_imports():
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]

    def names(extra):
        out = set()
        for req in extras[extra]:
            name = req.split(">")[0].split("=")[0].split("<")[0].strip()
            out |= names(name[6:-1]) if name.startswith("vqtam[") else {name.lower()}
        return out

    for extra in _extras.EXTRAS:
        wanted = {dist.lower() for _, dist in _extras.packages(extra)}
        assert wanted <= names(extra), (extra, wanted - names(extra))
    # and the code's own imports of each extra's packages are all listed in _extras
    listed = {name for pkgs in _extras.EXTRAS.values() for name, _ in pkgs}
    for path in (ROOT / "src" / "vqtam").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):  # real imports, not prose
            if isinstance(node, ast.Import):
                tops = [alias.name.split(".")[0] for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                tops = [node.module.split(".")[0]]
            else:
                continue
            for top in tops:
                top = {"mpl_toolkits": "matplotlib"}.get(top, top)  # matplotlib ships it
                if top.startswith("_") or top in _CORE or top in sys.stdlib_module_names:
                    continue  # the core's own dependencies, or Python's standard library
                assert top in listed, (path.name, top)


_CORE = {
    "numpy",
    "scipy",
    "numba",
    "sklearn",
    "threadpoolctl",
    "vqtam",
    "__future__",
    "abc",
    "argparse",
    "base64",
    "collections",
    "contextlib",
    "csv",
    "ctypes",
    "dataclasses",
    "datetime",
    "difflib",
    "errno",
    "fcntl",
    "functools",
    "html",
    "importlib",
    "inspect",
    "io",
    "itertools",
    "json",
    "math",
    "numbers",
    "os",
    "pathlib",
    "platform",
    "resource",
    "random",
    "re",
    "shlex",
    "shutil",
    "stat",
    "string",
    "sys",
    "tempfile",
    "textwrap",
    "threading",
    "time",
    "tomllib",
    "typing",
    "warnings",
    "zipfile",
    "concurrent",
    "heapq",
    "operator",
    "signal",
    "subprocess",
    "socket",
    "struct",
    "traceback",
    "types",
    "uuid",
    "weakref",
    "copy",
    "hashlib",
    "enum",
    "bisect",
    "queue",
    "statistics",
    "fnmatch",
    "glob",
    "gzip",
    "pickle",
    "array",
    "codecs",
    "secrets",
    "select",
    "selectors",
    "tracemalloc",
    "xml",  # the standard library's ElementTree: a URDF's joint efforts
    "an",
    "the",
}
