r"""VQTAM, the Vector-Quantized Temporal Associative Memory, as a scikit-learn regressor.

Each neuron i of a Self-Organizing Map carries a weight vector split in two parts (eq. 5),

.. math:: \mathbf{w}_i = \begin{pmatrix} \mathbf{w}_i^{in} \\ \mathbf{w}_i^{out} \end{pmatrix},

trained on the extended vectors x(t) = [x_in(t), x_out(t)]. The winner is found on the input
part only (eq. 6), both parts are updated (eqs. 7-8), and the prediction is the output part of
the winner (eq. 10):

.. math::

    i^*(t) = \arg\min_i \|\mathbf{x}^{in}(t) - \mathbf{w}_i^{in}(t)\|, \qquad
    \Delta\mathbf{w}_i = \eta(t)\, h(i^*, i; t)\, [\mathbf{x}(t) - \mathbf{w}_i(t)], \qquad
    \hat{\mathbf{y}} = \mathbf{w}_{i^*}^{out}.

Reference: G. A. Barreto and A. F. R. Araujo, "Identification and control of dynamical systems
using the self-organizing map", IEEE Trans. Neural Networks 15(5), 2004,
doi:10.1109/TNN.2004.832825; and the paper this project is built from (shared/paper).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, TransformerMixin
from sklearn.utils.validation import check_is_fitted

from ._estimator_fit import ALGORITHMS, OUTPUTS, FitMixin
from ._estimator_state import StateMixin
from ._validation import as_generator, check_xy
from .fastpath import one_row_predict
from .som.dask_batch import fit_model, is_dask_array
from .som.kernels import FEW_ROWS, winners_few
from .som.train import find_winners

__all__ = ["ALGORITHMS", "OUTPUTS", "VQTAM"]


class VQTAM(RegressorMixin, TransformerMixin, FitMixin, StateMixin, BaseEstimator):
    """Vector-Quantized Temporal Associative Memory (eqs. 5-10).

    Parameters
    ----------
    n_neurons : int or tuple of int, default=50
        Number of neurons of a chain, or ``(rows, cols)`` of a 2-D map. The paper: 50.
    topology : {"chain", "rect", "hex"}, optional
        Lattice of the neurons; default ``"chain"`` for an int ``n_neurons``, ``"rect"`` for a
        tuple.
    neighborhood : {"bubble", "gaussian"}, default="bubble"
        h(i*, i; t): rectangular (the paper recommends it: lower error, cheaper) or Gaussian.
    eta0 : float in (0, 1], default=0.9
        Initial learning rate eta(0). Unused by ``algorithm="batch"``.
    sigma0 : float >= 0, default=25.0
        Initial neighbourhood width sigma(0), lattice units.
    n_iter : int >= 1, default=5000
        T: training iterations. Online: single-vector updates (eqs. 6-8). Batch: full passes.
    schedule : {"linear", "exponential", "inverse"}, default="linear"
        Decay of eta(t) and sigma(t); ``"linear"`` is the paper's x0 (1 - t/T).
    eta_final, sigma_final : float, optional
        Values reached at t = T (default 0 for linear, start/100 for the others).
    init : {"sample", "uniform", "pca"} or array_like, default="sample"
        Initial weights: random training vectors, uniform in the data's box, the plane of the
        principal components, or an array of shape (n_neurons, d_in + d_out) to start from.
    order : {"random", "cyclic"}, default="random"
        Order of presentation of the training vectors in online training (random: a new
        permutation each epoch, from ``random_state``).
    algorithm : {"online", "batch"}, default="online"
    winner_mask : array_like, optional
        Non-negative weight of each feature of [x_in, x_out] in the winner search. Default: the
        VQTAM mask [1, ..., 1, 0, ..., 0] (eq. 6). Shape (d_in,) or (d_in + d_out,). Output
        features with a positive weight take part in the winner search during training only;
        prediction, which knows x_in alone, uses the input part.
    output : {"winner", "llm", "ksom"}, default="winner"
        ``"winner"``: y_hat = w_{i*}^out (eq. 10, the paper's). ``"llm"``: plus a local linear
        term A_{i*} (x_in - w_{i*}^in), A learned with the map (online training only).
        ``"ksom"``: a ridge affine model fitted to the ``k_neighbors`` nearest prototypes. See
        :mod:`vqtam.som.local`.
    k_neighbors : int >= 1, default=12
        K of ``output="ksom"``.
    ridge : float >= 0, default=1e-3
        Ridge weight of ``output="ksom"``, relative to the spread of the K prototypes.
    projection : {"manifold", "none"}, default="manifold"
        Local models only: first project x_in onto the training inputs' local subspace at
        the winner (stabilises free rollouts; ``"none"``: the models as published). See
        :mod:`vqtam.som.local`.
    random_state : None, int or numpy.random.Generator
        Seed of the initialisation and of the order of presentation.

    Attributes
    ----------
    weights_in_ : ndarray, shape (n_neurons, d_in)
        w_i^in.
    weights_out_ : ndarray, shape (n_neurons, d_out)
        w_i^out.
    lattice_ : vqtam.som.Lattice
        Neuron positions r_i.
    n_features_in_ : int
        d_in.
    n_outputs_ : int
        d_out.
    n_iter_ : int
        Training iterations done so far (``partial_fit`` adds to it).
    quantization_error_ : float
        Mean distance of the training inputs to their winner (masked metric of eq. 6), in the
        units of x_in.
    output_ : vqtam.outputs.Output
        The output object (:mod:`vqtam.outputs`): how the prediction is read off the map, its
        learned local state and its section of the fast path.
    local_maps_ : ndarray, shape (n_neurons, d_out, d_in)
        A_i, only with ``output="llm"``.
    centres_ : ndarray, shape (n_neurons, d_in)
        Centroids c_i of the inputs each neuron won; local outputs with
        ``projection="manifold"`` only.
    bases_ : ndarray, shape (n_neurons, d_in, r)
        Principal directions of the local subspaces (unused columns zero); same condition.

    Examples
    --------
    >>> import numpy as np
    >>> from vqtam import VQTAM
    >>> X = np.linspace(0, 1, 20)[:, None]
    >>> model = VQTAM(n_neurons=20, sigma0=5, n_iter=2000, random_state=0).fit(X, X[:, 0] ** 2)
    >>> float(abs(model.predict([[0.5]])[0] - 0.25)) < 0.05
    True
    """

    def __init__(
        self,
        n_neurons: int | tuple[int, int] = 50,
        *,
        topology: str | None = None,
        neighborhood: str = "bubble",
        eta0: float = 0.9,
        sigma0: float = 25.0,
        n_iter: int = 5000,
        schedule: str = "linear",
        eta_final: float | None = None,
        sigma_final: float | None = None,
        init: str = "sample",
        order: str = "random",
        algorithm: str = "online",
        winner_mask: Any = None,
        output: str = "winner",
        k_neighbors: int = 12,
        ridge: float = 1e-3,
        projection: str = "manifold",
        random_state: Any = None,
    ) -> None:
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

    # ------------------------------------------------------------------ training
    # (the checks, initial weights and the kernels' call: vqtam._estimator_fit.FitMixin)
    def fit(self, X, y, *, client=None) -> VQTAM:
        """Train the map on input-output pairs (eqs. 5-8).

        Parameters
        ----------
        X : array_like or dask.array.Array, shape (n_samples, d_in)
            x_in(t), e.g. the delay vectors of eq. 12. A dask array (batch training only)
            trains chunk by chunk on the workers (:mod:`vqtam.som.dask_batch`).
        y : array_like or dask.array.Array, shape (n_samples, d_out) or (n_samples,)
            x_out(t), e.g. the next state theta(t + 1).
        client : dask.distributed.Client, optional
            Train on this cluster (batch training; NumPy inputs are sent to it once).

        Returns
        -------
        self
        """
        if client is not None or is_dask_array(X) or is_dask_array(y):
            return fit_model(self, X, y, client=client)
        self._check_params()
        X, y, Y, XY = self._validate_fit_data(X, y, reset=True)
        self._y_ndim = y.ndim
        self.n_outputs_ = Y.shape[1]
        self.lattice_ = self._make_lattice()
        d_in = X.shape[1]
        self._winner_mask = self._mask(d_in, self.n_outputs_)
        rng = as_generator(self.random_state)
        W = self._initial_weights(XY, rng)
        self._start_output(d_in)
        n_iter = int(self.n_iter)
        W, prepared = self._train(W, XY, None, rng, n_iter, order=None)
        self._store(W, d_in)
        self.n_iter_ = n_iter
        self._after_training(X, XY, prepared)
        return self

    def partial_fit(self, X, y) -> VQTAM:
        """Present each given pair once, in the given order, continuing the schedule.

        Iteration t of the whole stream uses eta(t), sigma(t) of the schedule over
        ``n_iter``; once t >= n_iter the last values are kept. On a fresh model the weights are
        initialised from the first batch. A sequence of ``partial_fit`` calls on consecutive
        chunks gives the same map as one ``fit`` with ``order="cyclic"`` and
        ``n_iter = len(stream)`` on the concatenated stream.

        Parameters
        ----------
        X : array_like, shape (n_samples, d_in)
        y : array_like, shape (n_samples, d_out) or (n_samples,)

        Returns
        -------
        self
        """
        first = not hasattr(self, "weights_in_")
        self._check_params()
        X, y, Y, XY = self._validate_fit_data(X, y, reset=first)
        if first:
            self._y_ndim = y.ndim
            self.n_outputs_ = Y.shape[1]
            self.lattice_ = self._make_lattice()
            self._winner_mask = self._mask(X.shape[1], self.n_outputs_)
            rng = as_generator(self.random_state)
            W = self._initial_weights(XY, rng)
            self._start_output(X.shape[1])
            self.n_iter_ = 0
        else:
            if Y.shape[1] != self.n_outputs_:
                raise ValueError(
                    f"y has {Y.shape[1]} output features, but {type(self).__name__} was "
                    f"trained with {self.n_outputs_}"
                )
            W = np.hstack([self.weights_in_, self.weights_out_])
        t = self.n_iter_ + np.arange(len(XY))
        W, _ = self._train(W, XY, t, None, int(self.n_iter), order=np.arange(len(XY)))
        self._store(W, X.shape[1])
        self.n_iter_ += len(XY)
        self._after_training(X)
        return self

    # The learned local state lives in the output object; these read it (AttributeError, so
    # that ``hasattr`` says False, when the output has none).
    def _output_state(self, name: str, attr: str):
        out = getattr(self, "output_", None)
        value = getattr(out, attr, None)
        if value is None:  # the projection's subspaces
            value = getattr(getattr(out, "projection", None), attr, None)
        if value is None:
            raise AttributeError(
                f"{type(self).__name__} with output={self.output!r} has no {name}"
            )
        return value

    @property
    def local_maps_(self) -> np.ndarray:
        """A_i (n_neurons, d_out, d_in), ``output="llm"`` only."""
        return self._output_state("local_maps_", "local_maps")

    @property
    def centres_(self) -> np.ndarray:
        """c_i (n_neurons, d_in), local outputs with ``projection="manifold"`` only."""
        return self._output_state("centres_", "centres")

    @property
    def bases_(self) -> np.ndarray:
        """U_i (n_neurons, d_in, r), local outputs with ``projection="manifold"`` only."""
        return self._output_state("bases_", "bases")

    # ------------------------------------------------------------------ prediction
    def _input_metric(self) -> tuple[np.ndarray, np.ndarray]:
        mask_in = self._winner_mask[: self.n_features_in_]
        active = np.flatnonzero(mask_in > 0)
        return active, np.ascontiguousarray(mask_in[active])

    def _winners(self, X: np.ndarray, prune: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Winners and squared distances of validated inputs X (n, d_in) on x_in (eq. 6);
        ``prune``: skip lattice blocks that cannot win (exact; worth it on a trained map)."""
        active, mask_w = self._input_metric()
        if len(X) <= FEW_ROWS:  # the online kernel's own search (compiled already)
            WT = np.ascontiguousarray(self.weights_in_.T)
            # writable and C-contiguous, the layout the kernel was compiled for (a read-only
            # array would compile it once more)
            X = X if X.flags.writeable and X.flags.c_contiguous else np.array(X, order="C")
            return winners_few(WT, X, active, mask_w)
        lattice = self.lattice_ if prune else None
        return find_winners(self.weights_in_, X[:, active], active, mask_w, lattice)

    def _check_X(self, X) -> np.ndarray:
        check_is_fitted(self)
        return check_xy(self, X, reset=False)

    def winner(self, X) -> np.ndarray:
        """Index of the winning neuron of each input (eq. 6), ties to the lowest index.

        Parameters
        ----------
        X : array_like, shape (n_samples, d_in)

        Returns
        -------
        ndarray of int64, shape (n_samples,)
        """
        return self._winners(self._check_X(X))[0]

    def predict(self, X) -> np.ndarray:
        """Output part of the winner, y_hat = w_{i*}^out (eq. 10).

        Parameters
        ----------
        X : array_like, shape (n_samples, d_in)

        Returns
        -------
        ndarray, shape (n_samples, d_out), or (n_samples,) if trained on a 1-D ``y``
        """
        one = one_row_predict(self, X, 1)
        if one is not None:  # one float64 row: checked and searched in one compiled call
            return one[:1] if self._y_ndim == 1 else one[None, :]
        X = self._check_X(X)
        out = self._predict_checked(X)
        return out[:, 0] if self._y_ndim == 1 else out

    def _predict_checked(self, X: np.ndarray) -> np.ndarray:
        """Outputs (n, d_out) for validated inputs (eq. 10, or the local models)."""
        win, _ = self._winners(X)
        return self.output_.predict(X, win, self._distances, self.weights_in_, self.weights_out_)

    def transform(self, X) -> np.ndarray:
        """Distance of each input to every neuron's input part (masked metric of eq. 6).

        Parameters
        ----------
        X : array_like, shape (n_samples, d_in)

        Returns
        -------
        ndarray, shape (n_samples, n_neurons)
        """
        return self._distances(self._check_X(X))

    def _distances(self, X: np.ndarray) -> np.ndarray:
        active, mask_w = self._input_metric()
        diff = X[:, None, active] - self.weights_in_[None, :, active]
        return np.sqrt(np.einsum("snk,k->sn", diff * diff, mask_w))

    def fast_path(self, n_dims: int | None = None, n_delay: int | None = None, lag: int = 1):
        """A compiled, preallocated predictor for control loops; see :mod:`vqtam.fastpath`.

        It serves every ``output``: the winner's output part (eq. 10), the local linear maps
        and the K-nearest-prototype model, with the same results as :meth:`predict`.

        Parameters
        ----------
        n_dims : int, optional
            Size of one state in a delay-line input (enables ``step``); default: d_in.
        n_delay : int, optional
            Length of the delay line at the front of x_in (default d_in); the rest (a
            context label) is left alone by ``step`` and ``feedback``.
        lag : int, default=1
            Spacing of the delay line's taps (see :func:`vqtam.delay_embed`): ``reset`` then
            takes the whole window of (n_delay / n_dims - 1) lag + 1 states.
        """
        from .fastpath import FastPredictor

        check_is_fitted(self)
        return FastPredictor(
            self.weights_in_,
            self.weights_out_,
            self._winner_mask[: self.n_features_in_],
            n_dims,
            n_delay=n_delay,
            lag=lag,
            section=self.output_.pack_fastpath(self.weights_in_, self.weights_out_),
        )

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        tags.target_tags.single_output = True
        # A winner-take-all regressor: its output takes at most n_neurons distinct values, and
        # the paper's defaults (a 50-neuron chain, sigma0 = 25) are tuned for about ten
        # trajectory states, not for scikit-learn's generic 10-D regression check, where it
        # reaches R^2 of about 0.44 (0.74 with 100 neurons, sigma0 = 10, 20000 iterations).
        tags.regressor_tags.poor_score = True
        return tags
