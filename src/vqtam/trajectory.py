r"""Predictive modelling of trajectories (section 3.1 of the paper).

:class:`TrajectoryModel` couples the tapped delay line (:func:`vqtam.delay_embed`, eq. 12) with
a :class:`vqtam.VQTAM` map, so that the next state is predicted from the last ``memory`` states
(eqs. 11 and 13),

.. math:: \hat{\boldsymbol\theta}(t+1) = \mathbf{w}^{out}_{i^*}(t), \qquad
          i^* = \arg\min_i \|[\boldsymbol\theta(t), \dots, \boldsymbol\theta(t-n+1)]
                           - \mathbf{w}^{in}_i\|,

and reproduces a learned trajectory by feeding each prediction back (Fig. 2). It works for any
number of dimensions: 6 PUMA joints, 7-joint arms, 2-D handwriting.

Beyond the paper: the map is sized from the data unless told otherwise (``preset="data"``, see
:mod:`vqtam.sizing`; ``TrajectoryModel.paper()`` is the paper's configuration), the taps of the
delay line may be spaced in time (``lag``, chosen from the data by
:func:`vqtam.memory.choose_lag`), and the model is a scikit-learn estimator whose samples are
whole demonstrations (:mod:`vqtam.model_selection`).

Every model that the robot loop and the study drive (this one and the baselines) offers the same
interface: ``memory``, ``n_dims_``, ``fit(trajectories, cyclic=...)``,
``predict_next(history)``, ``rollout(initial_history, n_steps, ...)``, ``start_histories_``.

Several trajectories can share one map. When they share states (a common via point, the same
start), ``context="label"`` appends a one-hot trajectory label to x_in, in the spirit of the CTH
network's fixed context, and :meth:`TrajectoryModel.select` gives a model bound to one label
that plugs into the robot loop like any other.
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator

from ._trajectory_context import TrajectoryContextMixin
from ._trajectory_state import TrajectoryStateMixin
from ._validation import check_array, check_choice, check_fitted, check_int
from .estimator import VQTAM
from .fastpath import one_row_predict
from .memory import (
    choose_lag,
    delay_embed,
    hold_goal,
    prepare_sequences,
    start_histories,
)
from .memory import history_length as _history_length
from .model_selection import TrajectoryScoreMixin
from .rollout import check_history, rollout_delay_line
from .selected import SelectedTrajectory
from .sizing import PAPER, PRESETS, data_sizes, sizing_hint

__all__ = [
    "PAPER",
    "PRESETS",
    "SelectedTrajectory",
    "TrajectoryModel",
    "prepare_sequences",
    "sizing_hint",
    "start_histories",
]

_VQTAM_PARAMS = tuple(p for p in inspect.signature(VQTAM.__init__).parameters if p != "self")


class TrajectoryModel(
    TrajectoryContextMixin, TrajectoryStateMixin, TrajectoryScoreMixin, BaseEstimator
):
    """Learn sequences of states, predict the next one, reproduce them (eqs. 11-13).

    A scikit-learn estimator whose samples are whole trajectories: ``get_params``,
    ``set_params`` and ``clone`` work, :meth:`score` is minus the one-step RMSE, and
    :class:`vqtam.model_selection.LeaveOneDemonstrationOut` cross-validates over
    demonstrations (see :mod:`vqtam.model_selection`).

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
        training set (:func:`vqtam.sizing.data_sizes`: 2 neurons per training state,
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
    start_histories_ : list of ndarray, shape (n_history_, n_dims)
        First window of each training sequence: the operator's initial state for a rollout.
    training_sequences_ : list of ndarray
        The sequences the model was trained on (closing repeats removed when cyclic).
    cyclic_ : bool
    context_scale_ : float or None
        Scale of the one-hot context (None without context).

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

    # ------------------------------------------------------------------ training
    def _resolve_lag(self, training: list[np.ndarray], cyclic: bool) -> int:
        if self.lag is not None:
            return check_int(self.lag, "lag", minimum=1)
        if self.preset == "paper":
            return 1
        memory = check_int(self.memory, "memory", minimum=1)
        return choose_lag(training, memory, cyclic)

    def _resolve_params(self, n_pairs: int) -> dict[str, Any]:
        given = self.params
        if self.preset == "paper":
            base = dict(PAPER)
        else:
            base = data_sizes(n_pairs, given.get("n_neurons"))
        return {**base, **given}

    def fit(self, trajectories, cyclic: bool = False) -> TrajectoryModel:
        """Train on one trajectory or several.

        Parameters
        ----------
        trajectories : array_like, shape (n_states, n_dims), or list of such arrays
            States in time order, radians for joint angles. Several trajectories are embedded
            separately (no window crosses from one to the next) and learned in one map.
        cyclic : bool, default=False
            Closed trajectories: the successor of the last state is the first. A last state
            equal to the first (as in the paper's eights) is a repeat, not a transition.

        Returns
        -------
        self
        """
        check_choice(self.preset, "preset", PRESETS)
        memory, cyclic, seqs, training, _ = prepare_sequences(trajectories, self.memory, cyclic)
        lag = self._resolve_lag(training, cyclic)
        memory, cyclic, seqs, training, starts = prepare_sequences(seqs, memory, cyclic, lag)
        if not cyclic:  # the goal of an open trajectory is a fixed point of the map
            seqs = hold_goal(seqs, _history_length(memory, lag))
        x_in, x_out, seq, _ = delay_embed(seqs, memory, cyclic=cyclic, return_index=True, lag=lag)
        self.context_scale_ = self._context_scale(x_in)
        self.n_labels_ = len(seqs)
        if self.context_scale_ is not None:
            x_in = np.hstack([x_in, self.context_scale_ * np.eye(len(seqs))[seq]])
        self.vqtam_params_ = self._resolve_params(len(x_in))
        self.estimator_ = VQTAM(**self.vqtam_params_).fit(x_in, x_out)
        self.lag_ = lag
        self.n_history_ = _history_length(memory, lag)
        self.n_dims_ = seqs[0].shape[1]
        self.cyclic_ = cyclic
        self.start_histories_ = starts
        self.training_sequences_ = training
        return self

    # ------------------------------------------------------------------ prediction
    def _check_history(self, history, name: str = "history") -> np.ndarray:
        check_fitted(self, "estimator_")
        return check_history(history, self.n_history_, self.n_dims_, name, lag=self.lag_)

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
        state = self.__dict__
        if label is None and state.get("context_scale_", 0) is None and state.get("lag_") == 1:
            one = one_row_predict(self.estimator_, history, self.n_history_)
            if one is not None:  # float64 (memory, n_dims), checked in one compiled call
                return one
        h = self._check_history(history)
        return self.estimator_._predict_checked(self._input(h, label)[None, :])[0]

    def predict(self, histories, label: int | None = None) -> np.ndarray:
        """One-step predictions for many histories.

        Parameters
        ----------
        histories : array_like, shape (n, n_history_, n_dims)
        label : int, optional
            As in :meth:`predict_next`.

        Returns
        -------
        ndarray, shape (n, n_dims)
        """
        check_fitted(self, "estimator_")
        h = check_array(histories, "histories", ndim=3)
        if h.shape[1:] != (self.n_history_, self.n_dims_):
            raise ValueError(
                f"histories must have shape (n, {self.n_history_}, {self.n_dims_}), got {h.shape}"
            )
        x = np.ascontiguousarray(h[:, ::-1, :][:, :: self.lag_].reshape(len(h), -1))
        ctx = self._context(label)
        x = np.hstack([x, np.tile(ctx, (len(x), 1))])
        return self.estimator_._predict_checked(x).reshape(len(h), self.n_dims_)

    def winner(self, history, label: int | None = None) -> int:
        """Index of the winning neuron for a history (n_history_, n_dims)."""
        h = self._check_history(history)
        return int(self.estimator_._winners(self._input(h, label)[None, :])[0][0])

    def novelty(self, history, label: int | None = None) -> float:
        """Distance of the history's input vector to its winner (units of the states).

        Compared with ``estimator_.quantization_error_`` it tells how far a state is from
        anything learned; the robot supervisor stops reproduction when it is too far.
        """
        h = self._check_history(history)
        _, d2 = self.estimator_._winners(self._input(h, label)[None, :])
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
        return rollout_delay_line(
            fast.predict,
            self._input(h, label),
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
        context = self._context(label)
        fast = self.estimator_.fast_path(
            n_dims=self.n_dims_, n_delay=self.memory * self.n_dims_, lag=self.lag_
        )
        fast.x_in[self.memory * self.n_dims_ :] = context
        return fast
