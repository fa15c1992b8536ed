r"""Predictive modelling of trajectories (section 3.1 of the paper).

:class:`TrajectoryModel` couples the tapped delay line (:func:`vqtam.delay_embed`, eq. 12) with
a :class:`vqtam.VQTAM` map, so that the next state is predicted from the last ``memory`` states
(eqs. 11 and 13),

.. math:: \hat{\boldsymbol\theta}(t+1) = \mathbf{w}^{out}_{i^*}(t), \qquad
          i^* = \arg\min_i \|[\boldsymbol\theta(t), \dots, \boldsymbol\theta(t-n+1)]
                           - \mathbf{w}^{in}_i\|,

and reproduces a learned trajectory by feeding each prediction back (Fig. 2). It works for any
number of dimensions: 6 PUMA joints, 7-joint arms, 2-D handwriting.

Beyond the paper: the map is sized from the data (``preset="data"``, :mod:`vqtam.sizing`;
``TrajectoryModel.paper()`` is the paper's), the taps may be spaced in time (``lag``), several
trajectories may share one map with a one-hot label (``context="label"``, :meth:`select`), and
the model is a scikit-learn estimator (:mod:`vqtam.model_selection`). The class holds the
parameters and reads the map (predictions, rollout); the rest lives in rooms by role, each a
plain module the class calls or names, none importing this one back: fitting
(:mod:`vqtam._trajectory_fit`: ``fit`` and its warning), the context table
(:mod:`vqtam._trajectory_context`), the arrival of open trajectories
(:mod:`vqtam._trajectory_arrival`) and persistence (:mod:`vqtam._trajectory_state`: the .npz
state and the pickle entries).
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator

from ._trajectory_fit import fit_model
from ._trajectory_state import TrajectoryCodec, getstate, setstate
from ._validation import check_fitted
from .estimator import VQTAM
from .fastpath import one_row_predict
from .memory import prepare_sequences, start_histories
from .model_selection import TrajectoryScoreMixin
from .rollout import check_histories, check_history, rollout_delay_line
from .selected import SelectedTrajectory
from .sizing import PAPER, PRESETS, MapSizeWarning, sizing_hint

__all__ = [
    "PAPER",
    "PRESETS",
    "MapSizeWarning",
    "SelectedTrajectory",
    "TrajectoryModel",
    "prepare_sequences",
    "sizing_hint",
    "start_histories",
]

_VQTAM_PARAMS = tuple(p for p in inspect.signature(VQTAM.__init__).parameters if p != "self")


class TrajectoryModel(TrajectoryScoreMixin, BaseEstimator):
    """Learn sequences of states, predict the next one, reproduce them (eqs. 11-13).

    A scikit-learn estimator (``check_estimator`` passes; docs/core.md): ``fit(X, y=None,
    *, cyclic=...)`` takes a trajectory or a list of demonstrations, :meth:`score` is minus
    the one-step RMSE, :class:`vqtam.model_selection.LeaveOneDemonstrationOut`
    cross-validates over demonstrations, and in a ``Pipeline`` after a scaler
    :func:`vqtam.rollout.rollout_pipeline` rolls out in the data's units.

    Parameters
    ----------
    memory : int, default=2
        n_theta, the number of taps of the delay line (eq. 12). The paper: 2; 1 fails at a
        crossing via point.
    context : None, "label" or float, default=None
        Append a one-hot label of the training trajectory to x_in, so that trajectories that
        share states are told apart. ``"label"`` scales it to twice the extent of the
        training inputs (different labels never compete); a float gives the scale, in the
        units of the states. Then ``label=`` selects the trajectory at prediction time.
    lag : int >= 1, optional
        tau, the spacing of the taps in time steps (the embedding delay; see
        :mod:`vqtam.memory`): x_in(t) = [theta(t), theta(t - tau), ...]. Default: chosen
        from the data by :func:`vqtam.memory.choose_lag` (1, the paper's consecutive taps,
        wherever the states are sparse; more on dense trajectories that cross themselves);
        1 with ``preset="paper"``. A history then holds (memory - 1) tau + 1 states.
    preset : {"data", "paper"}, default="data"
        Where the settings not given come from. ``"data"``: the map is sized from the
        training set (:func:`vqtam.sizing.data_sizes`: 3 neurons per training state,
        sigma0 = 5, 300 epochs). ``"paper"``: the paper's configuration
        (:data:`vqtam.sizing.PAPER`: 50 neurons, eta0 = 0.9, sigma0 = 25, T = 5000, bubble,
        lag 1); also ``TrajectoryModel.paper()``.
    n_neurons, topology, neighborhood, eta0, sigma0, n_iter, schedule, eta_final, \
sigma_final, init, order, algorithm, winner_mask, output, k_neighbors, ridge, projection, \
random_state
        Parameters of :class:`vqtam.VQTAM`; None takes the preset's value, or VQTAM's
        default where the preset has none.

    Attributes
    ----------
    estimator_ : VQTAM
        The trained map; d_in = memory * n_dims (+ the labels), d_out = n_dims.
    vqtam_params_ : dict
        The parameters the map was built with (the preset's and the given ones).
    lag_ : int
        The tap spacing used.
    n_history_ : int
        States in a history: (memory - 1) lag_ + 1 (memory for consecutive taps).
    n_dims_ : int
        Size of one state (6 for the PUMA's joints).
    n_features_in_ : int
        The same, by scikit-learn's name (X's columns).
    start_histories_ : list of ndarray, shape (n_history_, n_dims)
        First window of each training sequence: the operator's initial state for a rollout.
    training_sequences_ : list of ndarray
        The sequences the model was trained on (closing repeats removed when cyclic).
    cyclic_ : bool
    arrival_ : vqtam._trajectory_arrival.Arrival or None
        How the rollout of an open fit arrives (it moves on from a stall off the goal and keeps
        within the map's reach); None for a cyclic fit.
    context_table_ : ContextTable
        The one-hot labels of the training trajectories (:mod:`vqtam._trajectory_context`);
        ``context_scale_`` (None without context) and ``n_labels_`` read it.

    Examples
    --------
    >>> import numpy as np
    >>> from vqtam import TrajectoryModel
    >>> t = np.linspace(0, 2 * np.pi, 9)[:-1]
    >>> circle = np.column_stack([np.cos(t), np.sin(t)])
    >>> model = TrajectoryModel(random_state=0).fit(circle, cyclic=True)
    >>> path = model.rollout(model.start_histories_[0], n_steps=8)
    >>> bool(np.allclose(path[-1], circle[0], atol=1e-3))
    True
    """

    #: The training parameters the paper counts for VQTAM (section 4, difference (ii)): the
    #: learning rate and the width of the neighbourhood (their initial values; both decay
    #: linearly to zero over T). Map size, T and the memory order are not counted, as in the
    #: paper; the baselines carry the same attributes for the study's cost table.
    training_parameters = ("eta0", "sigma0")
    n_training_parameters = 2

    def __init__(
        self,
        memory: int = 2,
        context: Any = None,
        lag: int | None = None,
        preset: str = "data",
        *,
        n_neurons: int | tuple[int, int] | None = None,
        topology: str | None = None,
        neighborhood: str | None = None,
        eta0: float | None = None,
        sigma0: float | None = None,
        n_iter: int | None = None,
        schedule: str | None = None,
        eta_final: float | None = None,
        sigma_final: float | None = None,
        init: Any = None,
        order: str | None = None,
        algorithm: str | None = None,
        winner_mask: Any = None,
        output: str | None = None,
        k_neighbors: int | None = None,
        ridge: float | None = None,
        projection: str | None = None,
        random_state: Any = None,
    ) -> None:
        self.memory = memory
        self.context = context
        self.lag = lag
        self.preset = preset
        self.n_neurons = n_neurons
        self.topology = topology
        self.neighborhood = neighborhood
        self.eta0 = eta0
        self.sigma0 = sigma0
        self.n_iter = n_iter
        self.schedule = schedule
        self.eta_final = eta_final
        self.sigma_final = sigma_final
        self.init = init
        self.order = order
        self.algorithm = algorithm
        self.winner_mask = winner_mask
        self.output = output
        self.k_neighbors = k_neighbors
        self.ridge = ridge
        self.projection = projection
        self.random_state = random_state

    @classmethod
    def paper(cls, **params: Any) -> TrajectoryModel:
        """The paper's configuration (:data:`vqtam.sizing.PAPER`, lag 1), ``params`` on top."""
        return cls(preset="paper", **params)

    @property
    def params(self) -> dict[str, Any]:
        """The VQTAM parameters given (not None), as passed to the constructor."""
        return {k: getattr(self, k) for k in _VQTAM_PARAMS if getattr(self, k) is not None}

    # ------------------------------------------------------------------ fitting
    def fit(self, X, y=None, *, cyclic: bool = False) -> TrajectoryModel:
        """Train on one trajectory or several.

        Parameters
        ----------
        X : array_like, shape (n_states, n_dims), or list of such arrays
            States in time order, radians for joint angles. Several trajectories
            (demonstrations) are embedded separately (no window crosses from one to the next)
            and learned in one map.
        y : None
            Ignored (scikit-learn's place for a target: the targets are the next states).
        cyclic : bool, default=False
            Closed trajectories: the successor of the last state is the first. A last state
            equal to the first (as in the paper's eights) is a repeat, not a transition.

        Returns
        -------
        self

        Warns
        -----
        MapSizeWarning
            The map is too small for the data (fewer neurons than training states, or a
            quantisation error comparable to the spacing of successive inputs); the
            message names the fix (:func:`vqtam.sizing.map_size_problem`).
        """
        fit_model(self, X, y, cyclic)
        return self

    # ------------------------------------------------------------------ context (labels)
    @property
    def context_scale_(self) -> float | None:
        """Scale of the one-hot context (None without context); see ``context_table_``."""
        return self.context_table_.scale

    @property
    def n_labels_(self) -> int:
        """Training trajectories, the labels of a context model."""
        return self.context_table_.n_labels

    def select(self, label: int) -> SelectedTrajectory:
        """This model bound to one training trajectory (its context label).

        The result has the model interface (``memory``, ``predict_next``, ``rollout``,
        ``start_histories_``, ...) so that the robot loop and the study can drive it.
        """
        check_fitted(self, "estimator_")
        self.context_table_.vector(label)  # validates
        return SelectedTrajectory(self, int(label))

    # ------------------------------------------------------------------ prediction
    def _check_history(self, history, name: str = "history") -> np.ndarray:
        check_fitted(self, "estimator_")
        return check_history(history, self.n_history_, self.n_dims_, name, lag=self.lag_)

    def _row(self, history, label: Any) -> np.ndarray:
        """x_in of one checked history with its label's context, shape (1, d_in)."""
        h = self._check_history(history)  # checks the model is fitted first
        return self.context_table_.input(h, self.lag_, label)[None]

    def predict_next(self, history, label: int | None = None) -> np.ndarray:
        """Next state theta_hat(t + 1) from the last states (eq. 13).

        Parameters
        ----------
        history : array_like, shape (n_history_, n_dims)
            theta(t - n_history_ + 1), ..., theta(t): oldest row first (n_history_ = memory
            for consecutive taps).
        label : int, optional
            Training trajectory to follow; only (and always) for a model with a context.

        Returns
        -------
        ndarray, shape (n_dims,)
        """
        table = self.__dict__.get("context_table_")
        if label is None and table is not None and table.scale is None and self.lag_ == 1:
            one = one_row_predict(self.estimator_, history, self.n_history_)
            if one is not None:  # float64 (memory, n_dims), checked in one compiled call
                return one
        x = self._row(history, label)
        return self.estimator_._predict_checked(x)[0]

    def predict(self, X, label: int | None = None) -> np.ndarray:
        """One-step predictions for many histories, or for states held at rest.

        Parameters
        ----------
        X : array_like, shape (n, n_history_, n_dims) or (n, n_dims)
            Histories, oldest row first (as for :meth:`predict_next`); or, 2-D, one state per
            row, each read as the history of an arm held still there (the state repeated
            n_history_ times): the scikit-learn reading, so that a ``Pipeline`` ending in
            this model predicts (for ``memory=1`` it is eq. 13 itself).
        label : int, optional
            As in :meth:`predict_next`.

        Returns
        -------
        ndarray, shape (n, n_dims)
        """
        check_fitted(self, "estimator_")
        h = check_histories(X, self.n_history_, self.n_dims_, type(self).__name__)
        x = self.context_table_.inputs(h, self.lag_, label)
        return self.estimator_._predict_checked(x).reshape(len(h), self.n_dims_)

    def winner(self, history, label: int | None = None) -> int:
        """Index of the winning neuron for a history (n_history_, n_dims)."""
        x = self._row(history, label)
        return int(self.estimator_._winners(x)[0][0])

    def novelty(self, history, label: int | None = None) -> float:
        """Distance of the history's input vector to its winner (units of the states).

        Compared with ``estimator_.quantization_error_`` it tells how far a state is from
        anything learned; the robot supervisor stops reproduction when it is too far.
        """
        x = self._row(history, label)
        _, d2 = self.estimator_._winners(x)
        return float(np.sqrt(d2[0]))

    def rollout(
        self,
        initial_history,
        n_steps: int,
        noise_std: float = 0.0,
        random_state: Any = None,
        label: int | None = None,
    ) -> np.ndarray:
        """Free-running reproduction: each prediction is fed back as the newest state.

        Parameters
        ----------
        initial_history : array_like, shape (n_history_, n_dims)
            The operator's initial state(s), oldest row first.
        n_steps : int
            Number of states to generate.
        noise_std : float, default=0.0
            Standard deviation of Gaussian white noise added to every component of the input
            vector x_in at every step (the paper's noise test, Fig. 4b), units of the states.
            The clean prediction is what is fed back.
        random_state : None, int or numpy.random.Generator
            Seed of the noise.
        label : int, optional
            As in :meth:`predict_next`.

        Returns
        -------
        ndarray, shape (n_steps, n_dims)
            theta_hat(t + 1), ..., theta_hat(t + n_steps).
        """
        h = self._check_history(initial_history, "initial_history")
        fast = self.fast_path(label)
        arrival = getattr(self, "arrival_", None)  # open: move on from a stall, keep in reach
        predict = fast.predict if arrival is None else arrival.predictor(fast, self.estimator_)
        return rollout_delay_line(
            predict,
            self.context_table_.input(h, self.lag_, label),
            self.n_dims_,
            n_steps,
            noise_std=noise_std,
            random_state=random_state,
            n_delay=self.memory * self.n_dims_,
            lag=self.lag_,
            line=h,
        )

    def fast_path(self, label: int | None = None):
        """Compiled predictor with its own delay line, for control loops.

        Parameters
        ----------
        label : int, optional
            As in :meth:`predict_next`: the trajectory to follow, for a model with a context
            (the label stays in x_in after the delay line).

        Returns
        -------
        vqtam.fastpath.FastPredictor
            ``reset(history)`` then ``step(theta)`` per control step; see :mod:`vqtam.fastpath`.
        """
        check_fitted(self, "estimator_")
        context = self.context_table_.vector(label)
        fast = self.estimator_.fast_path(
            n_dims=self.n_dims_, n_delay=self.memory * self.n_dims_, lag=self.lag_
        )
        fast.x_in[self.memory * self.n_dims_ :] = context
        return fast

    # ------------------------------------------------------------------ persistence
    # What a fitted model consists of and how it is rebuilt (the .npz file and pickles) is
    # the persistence room's (:mod:`vqtam._trajectory_state`); the class names its entries.
    _get_state = TrajectoryCodec.encode
    _from_state = classmethod(TrajectoryCodec.decode)
    __getstate__ = getstate
    __setstate__ = setstate

    def save(self, path) -> None:
        """Save to ``path`` (.npz + JSON metadata, atomically); load with :func:`vqtam.load`."""
        from .io import save_model

        save_model(self, path)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        # The targets are the next states of X itself: y is not needed (and ignored).
        tags.target_tags.required = False
        # A winner-take-all map of states (see docs/core.md, "scikit-learn's checks").
        tags.input_tags.sparse = False
        tags.input_tags.allow_nan = False
        return tags
