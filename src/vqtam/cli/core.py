"""Core verbs: ``vqtam fit``, ``vqtam rollout``, ``vqtam info``.

Trajectory files are CSV (one column per dimension, radians, under an optional header row: a
CSV without one is read whole, and the verb says so on stderr), .npy or .npz; see
:func:`vqtam.io.read_trajectory`.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np

from ..sizing import MapSizeWarning, map_size_problem
from .errors import CLIError
from .types import finite_float, nonneg_float, nonneg_int, positive_int

__all__ = ["INITIAL_HELP", "register"]

#: ``--initial``'s help: the rows a start needs, which only the model file knows.
INITIAL_HELP = (
    "file whose last n_history rows start the {what}: the model's history, (memory - 1) "
    "* lag + 1 states (2 for the paper's map, e.g. 17 for memory 3 at lag 8; `vqtam info "
    "MODEL` prints n_history)"
)


def add_model_options(p: argparse.ArgumentParser) -> None:
    """Options shared by every verb that trains a TrajectoryModel.

    ``--preset`` picks the defaults of the map's options: sized from the data as the
    library's default ``TrajectoryModel()`` (``data``, the default of both), or the paper's
    map, ``TrajectoryModel.paper()`` (``paper``); an option given overrides them.
    """
    g = p.add_argument_group(
        "model (defaults: --preset data, as TrajectoryModel(); an option given overrides "
        "the preset)"
    )
    g.add_argument(
        "--preset",
        choices=("data", "paper"),
        default="data",
        help="data: sized from the data as TrajectoryModel() is (3 neurons per state, "
        "sigma0 5, 300 epochs, tap spacing chosen from the data); paper: the paper's map, "
        "TrajectoryModel.paper() (50 neurons, bubble, eta0 0.9, sigma0 25, T 5000, "
        "consecutive taps), for its 8-state eights (data)",
    )
    g.add_argument("--memory", type=positive_int, default=2, help="n_theta, past states (2)")
    g.add_argument(
        "--lag",
        type=positive_int,
        default=None,
        help="spacing of the delay taps, samples (paper: 1; data: chosen from the data)",
    )
    g.add_argument(
        "--n-neurons",
        type=positive_int,
        default=None,
        help="neurons of the chain (paper: 50; data: 3 per state)",
    )
    g.add_argument("--neighborhood", default=None, help="bubble | gaussian (bubble)")
    g.add_argument("--eta0", type=finite_float, default=None, help="initial learning rate (0.9)")
    g.add_argument(
        "--sigma0",
        type=finite_float,
        default=None,
        help="initial width, neurons (paper: 25; data: 5)",
    )
    g.add_argument(
        "--n-iter",
        type=positive_int,
        default=None,
        help="T iterations (paper: 5000; data: 300 per training pair)",
    )
    g.add_argument(
        "--readout",
        choices=("winner", "llm", "ksom"),
        default=None,
        help="what the map outputs: the winner's output part (eq. 10, the paper's), a "
        "local-linear map per neuron (llm) or a local fit over the winner's neighbours "
        "(ksom) (winner)",
    )
    g.add_argument(
        "--projection",
        choices=("manifold", "none"),
        default=None,
        help="local-linear readouts: project the input onto the neurons' local manifold "
        "(manifold)",
    )
    g.add_argument("--init", default=None, help="sample | uniform | pca (sample)")
    g.add_argument("--seed", type=int, default=0, help="random_state (0)")


def model_params(args: argparse.Namespace) -> dict:
    """The TrajectoryModel keyword arguments from :func:`add_model_options`.

    Options left at None are not passed, so the preset (or the library's default) decides.
    """
    given = {
        "lag": args.lag,
        "n_neurons": args.n_neurons,
        "neighborhood": args.neighborhood,
        "eta0": args.eta0,
        "sigma0": args.sigma0,
        "n_iter": args.n_iter,
        "output": args.readout,
        "projection": args.projection,
        "init": args.init,
    }
    return {
        "preset": args.preset,
        "memory": args.memory,
        "random_state": args.seed,
        **{k: v for k, v in given.items() if v is not None},
    }


def read_states(path: Path, notes: list[str]) -> np.ndarray:
    """A trajectory file's states; a CSV without a header row is read whole, and said so: the
    note is appended to ``notes``, which the verb prints once it has succeeded (an error stays
    one line)."""
    from ..io import csv_has_header, read_trajectory

    states, _ = read_trajectory(path)
    if path.suffix.lower() == ".csv" and not csv_has_header(path):
        notes.append(f"note: {path} has no header row: read all {len(states)} rows as states")
    return states


def print_notes(notes: list[str]) -> None:
    """The notes of a verb that succeeded, on standard error."""
    for line in notes:
        print(line, file=sys.stderr)


def _cmd_fit(args: argparse.Namespace) -> int:
    from ..trajectory import TrajectoryModel

    notes: list[str] = []
    trajectories = [read_states(p, notes) for p in args.trajectories]
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", MapSizeWarning)
            model = TrajectoryModel(**model_params(args)).fit(trajectories, cyclic=args.cyclic)
    except ValueError as exc:  # name the file, not the position in the list
        text = str(exc)
        for i, p in reversed(list(enumerate(args.trajectories))):
            text = text.replace(f"trajectories[{i}]", str(p)).replace(f"X[{i}]", str(p))
        if text == str(exc) and len(args.trajectories) == 1:
            text = f"{args.trajectories[0]}: {text}"
        raise CLIError(text) from None
    model.save(args.output)
    est = model.estimator_
    print(
        f"trained {est.lattice_.n_neurons} neurons ({model.preset} preset) on "
        f"{len(trajectories)} trajectory(ies) of {model.n_dims_} dims, memory {model.memory}, "
        f"lag {model.lag_} (history of {model.n_history_} states); quantisation error "
        f"{est.quantization_error_:.3g} (input units); saved {args.output}"
    )
    print_notes(notes)
    if any(issubclass(w.category, MapSizeWarning) for w in caught):
        print(f"warning: {map_size_problem(model, cli=True)}", file=sys.stderr)
    return 0


def _cmd_rollout(args: argparse.Namespace) -> int:
    from ..io import load, write_trajectory
    from ..trajectory import TrajectoryModel

    model = load(args.model)
    if not isinstance(model, TrajectoryModel):
        raise CLIError(f"{args.model} holds a {type(model).__name__}, not a TrajectoryModel")
    notes: list[str] = []
    if args.initial is not None:
        initial = read_states(args.initial, notes)
        rows = getattr(model, "n_history_", model.memory)  # (memory - 1) lag + 1 states
        if initial.shape[0] < rows:
            raise CLIError(
                f"--initial {args.initial} has {initial.shape[0]} rows; the model needs the "
                f"last {rows} states"
            )
        initial = initial[-rows:]
    else:
        n_seq = len(model.start_histories_)
        if args.start >= n_seq:
            raise CLIError(f"--start must be < {n_seq} (training sequences), got {args.start}")
        initial = model.start_histories_[args.start]
    problem = map_size_problem(model, cli=True)
    if problem:
        print(f"warning: {problem}", file=sys.stderr)
    steps = args.steps
    if steps is None:
        steps = len(model.training_sequences_[args.start if args.initial is None else 0])
    path = model.rollout(
        initial,
        steps,
        noise_std=np.deg2rad(args.noise_std_deg),
        random_state=args.seed,
    )
    if args.include_initial:
        path = np.vstack([initial, path])
    write_trajectory(args.output, path)
    print_notes(notes)
    print(f"wrote {len(path)} states of {model.n_dims_} dims to {args.output}")
    return 0


def model_info(model) -> dict:
    """Every fitted setting of a loaded model, for ``vqtam info`` (JSON-able).

    The delay line (memory, lag given and fitted, the history length a start needs), the
    data (dimensions, cyclic, training states, context), the map (preset, readout, sizes,
    training) and every parameter it was built with; ``map_size`` says whether the map is
    large enough for its data (:func:`vqtam.sizing.map_size_problem`).
    """
    est = getattr(model, "estimator_", model)
    info = {"kind": type(model).__name__}
    for key, attr in [
        ("preset", "preset"),
        ("memory", "memory"),
        ("lag", "lag"),
        ("lag_fitted", "lag_"),
        ("n_history", "n_history_"),
        ("n_dims", "n_dims_"),
        ("cyclic", "cyclic_"),
        ("context", "context"),
        ("context_scale", "context_scale_"),
        ("n_labels", "n_labels_"),
    ]:
        if hasattr(model, attr):
            info[key] = getattr(model, attr)
    if "memory" in info and "n_history" not in info:  # a model with consecutive taps
        info["n_history"] = info["memory"]
    lattice = getattr(est, "lattice_", None)
    if lattice is not None:  # a map (VQTAM, TrajectoryModel); the baselines have none
        info.update(
            {
                "output": est.output,
                "n_neurons": int(lattice.n_neurons),
                "lattice": list(lattice.shape),
                "topology": lattice.topology,
                "d_in": int(est.n_features_in_),
                "d_out": int(est.n_outputs_),
                "n_iter_done": int(est.n_iter_),
                "quantization_error": est.quantization_error_,
            }
        )
    seqs = getattr(model, "training_sequences_", None)
    if seqs is not None:
        info["training_states"] = [len(s) for s in seqs]
    if hasattr(est, "get_params"):
        info["params"] = {k: v for k, v in est.get_params().items() if k != "winner_mask"}
    if lattice is not None and seqs is not None:
        info["map_size"] = map_size_problem(model) or "fits its data"
    return info


def _cmd_info(args: argparse.Namespace) -> int:
    from ..io import load

    print(json.dumps(model_info(load(args.model)), indent=2, default=str))
    return 0


def register(sub) -> None:
    """Add ``fit``, ``rollout`` and ``info`` to the ``vqtam`` parser."""
    p = sub.add_parser(
        "fit",
        help="train a TrajectoryModel on trajectory files",
        description="Train a TrajectoryModel (tapped delay line + VQTAM) on one or more "
        "trajectories (CSV with one column per dimension in radians under an optional header "
        "row, .npy or .npz) and save it. Without options the model is the library's default, "
        "TrajectoryModel(), sized from the data; --preset paper gives the paper's map.",
    )
    p.add_argument("trajectories", nargs="+", type=Path, metavar="TRAJ")
    p.add_argument("-o", "--output", required=True, type=Path, help="model file (.npz)")
    p.add_argument(
        "--cyclic",
        action="store_true",
        help="closed trajectories (last state followed by the first)",
    )
    add_model_options(p)
    p.set_defaults(func=_cmd_fit)

    p = sub.add_parser(
        "rollout",
        help="reproduce a trajectory from a saved model (free running)",
        description="Feed each prediction back as the newest state and write the states.",
    )
    p.add_argument("model", type=Path, metavar="MODEL")
    p.add_argument("-o", "--output", required=True, type=Path, help=".csv, .npy or .npz")
    p.add_argument(
        "--steps", type=nonneg_int, default=None, help="states to generate (default: length)"
    )
    p.add_argument("--initial", type=Path, help=INITIAL_HELP.format(what="rollout"))
    p.add_argument(
        "--start", type=nonneg_int, default=0, help="training sequence to start from (0)"
    )
    p.add_argument(
        "--noise-std-deg",
        type=nonneg_float,
        default=0.0,
        help="std of input noise added at every step, degrees (0)",
    )
    p.add_argument("--seed", type=int, default=0, help="noise seed (0)")
    p.add_argument("--include-initial", action="store_true", help="write the initial states too")
    p.set_defaults(func=_cmd_rollout)

    p = sub.add_parser("info", help="describe a saved model")
    p.add_argument("model", type=Path, metavar="MODEL")
    p.set_defaults(func=_cmd_info)
