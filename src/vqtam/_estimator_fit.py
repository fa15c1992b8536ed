"""Training internals of :class:`vqtam.VQTAM`: parameter and data checks, initial weights,
the schedules and the call into the online or batch kernels (eqs. 5-8).

A mixin, so that ``VQTAM`` keeps one public face while this room holds the training mode;
:mod:`vqtam.som.dask_batch` calls the same methods for training on a cluster.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._validation import (
    check_array,
    check_choice,
    check_finite,
    check_int,
    check_real,
    check_xy,
    describe,
    in_range,
    record_n_features,
)
from .outputs import OUTPUTS as OUTPUT_CLASSES
from .outputs import Output, make_output
from .som import INITS, NEIGHBORHOODS, ORDERS, SCHEDULES, TOPOLOGIES, make_lattice
from .som.init import initialize
from .som.kernels import FEW_ROWS
from .som.local import PROJECTIONS
from .som.schedules import decay
from .som.train import BatchSearch, batch_epochs, final_winners, training_order

__all__ = ["ALGORITHMS", "OUTPUTS", "FitMixin"]

#: Training algorithms: the paper's online rule (eqs. 6-8) and the batch SOM.
ALGORITHMS = ("online", "batch")

#: How the output is read off the map: the winner's output part (eq. 10, the paper's), a
#: local linear map per neuron (LLM), or a local model on the K nearest prototypes (KSOM).
#: Each is one object of :mod:`vqtam.outputs`, held by the fitted estimator as ``output_``.
OUTPUTS = tuple(OUTPUT_CLASSES)

# Estimator class -> its parameter names (scikit-learn reads them from the signature each time).
_PARAM_NAMES: dict[type, tuple[str, ...]] = {}


class FitMixin:
    """The training mode of :class:`vqtam.VQTAM` (its ``fit`` and ``partial_fit`` call these)."""

    # ------------------------------------------------------------------ validation helpers
    def _check_params(self) -> None:
        check_choice(self.neighborhood, "neighborhood", NEIGHBORHOODS)
        check_choice(self.schedule, "schedule", SCHEDULES)
        if isinstance(self.init, str) or self.init is None:
            check_choice(self.init, "init", INITS)
        check_choice(self.order, "order", ORDERS)
        check_choice(self.algorithm, "algorithm", ALGORITHMS)
        if self.topology is not None:
            check_choice(self.topology, "topology", TOPOLOGIES)
        check_real(self.eta0, "eta0", low=0.0, high=1.0, low_open=True)
        check_real(self.sigma0, "sigma0", low=0.0)
        check_int(self.n_iter, "n_iter", minimum=1)
        check_choice(self.output, "output", tuple(OUTPUT_CLASSES))  # the live registry
        check_choice(self.projection, "projection", PROJECTIONS)
        check_int(self.k_neighbors, "k_neighbors", minimum=1)
        check_real(self.ridge, "ridge", low=0.0)
        if self.algorithm != "online" and not OUTPUT_CLASSES[self.output].supports_batch:
            raise ValueError(
                f"output={self.output!r} learns its local maps with the online rule; "
                f"use algorithm='online' (got algorithm={self.algorithm!r})"
            )

    def _make_lattice(self):
        topology = self.topology
        if topology is None:
            topology = "rect" if isinstance(self.n_neurons, (tuple, list)) else "chain"
        return make_lattice(self.n_neurons, topology)

    def _mask(self, d_in: int, d_out: int) -> np.ndarray:
        if self.winner_mask is None:
            return np.concatenate([np.ones(d_in), np.zeros(d_out)])
        mask = check_array(self.winner_mask, "winner_mask", ndim=(0, 1, 2), min_rows=0)
        if mask.ndim != 1 or mask.shape[0] not in (d_in, d_in + d_out):
            raise ValueError(
                f"winner_mask must have shape ({d_in},) or ({d_in + d_out},) for "
                f"{d_in} input and {d_out} output features, got {describe(self.winner_mask)}"
            )
        if mask.shape[0] == d_in:
            mask = np.concatenate([mask, np.zeros(d_out)])
        if not np.all(np.isfinite(mask)) or np.any(mask < 0):
            raise ValueError(f"winner_mask must be finite and >= 0, got {describe(mask)}")
        if not np.any(mask[:d_in] > 0):
            raise ValueError(
                "winner_mask must give a positive weight to at least one input feature "
                "(prediction finds the winner on x_in alone)"
            )
        return mask

    def _validate_fit_data(self, X, y, reset: bool):
        """Checked X and y, copied once into the joined training array [x_in, x_out].

        Returns
        -------
        X : ndarray, shape (n_samples, d_in)
            The checked inputs, a view of ``XY``'s first columns.
        y : ndarray
            The checked targets as given (1-D or 2-D; only their shape is used).
        Y : ndarray, shape (n_samples, d_out)
            The targets as 2-D, a view of ``XY``'s last columns.
        XY : ndarray, shape (n_samples, d_in + d_out)
            C-contiguous float64.
        """
        # shapes and types first, the values on the joined copy (one contiguous pass; a
        # strided view reads several times slower), n_features_in_ recorded only after both
        X, y = check_xy(
            self,
            X,
            y,
            reset=None if reset else False,
            multi_output=True,
            y_numeric=True,
            contiguous=False,
            check_values=False,
        )
        y2 = y.reshape(-1, 1) if y.ndim == 1 else y
        d_in = X.shape[1]
        XY = np.empty((X.shape[0], d_in + y2.shape[1]))
        XY[:, :d_in] = X
        XY[:, d_in:] = y2
        if not in_range(XY):
            check_finite(X, "X")  # raise naming the array and the first bad value
            check_finite(y, "y")
        if reset:
            record_n_features(self, X)
        return XY[:, :d_in], y, XY[:, d_in:], XY

    def _initial_weights(self, XY: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        if isinstance(self.init, str):
            return initialize(XY, self.lattice_, self.init, rng)
        W = check_array(self.init, "init", ndim=2, copy=True)
        want = (self.lattice_.n_neurons, XY.shape[1])
        if W.shape != want:
            raise ValueError(
                f"init must be one of {', '.join(map(repr, INITS))} or an array of shape "
                f"(n_neurons, d_in + d_out) = {want}, got an array of shape {W.shape}"
            )
        return W

    def _train(self, W, XY, t, rng, horizon, order) -> tuple[np.ndarray, BatchSearch | None]:
        """Run the training iterations ``t`` (indices into a schedule of length ``horizon``;
        None: the whole schedule, t = 0, ..., horizon - 1).

        Returns the new weights and, for a batch run, its prepared search (for the final
        pass of :meth:`_after_training`); None for the online rule."""
        eta = decay(self.schedule, self.eta0, horizon, self.eta_final, name="eta0")
        sigma = decay(self.schedule, self.sigma0, horizon, self.sigma_final, name="sigma0")
        n_steps = horizon
        if t is not None:
            t_clip = np.minimum(t, horizon - 1)
            eta, sigma, n_steps = eta[t_clip], sigma[t_clip], len(t)
        active = np.flatnonzero(self._winner_mask > 0)
        mask_w = np.ascontiguousarray(self._winner_mask[active])
        if self.algorithm == "batch" and order is None:
            return batch_epochs(W, XY, sigma, self.lattice_, active, mask_w, self.neighborhood)
        if order is None:
            order = training_order(len(XY), n_steps, self.order, rng)
        W = self.output_.train_online(
            W, XY, order, eta, sigma, self.lattice_, active, mask_w, self.neighborhood
        )
        return W, None

    def _start_output(self, d_in: int) -> None:
        """A fresh output object (:mod:`vqtam.outputs`) with its local state reset."""
        self.output_: Output = make_output(self.output, self._params())
        self.output_.start(self.lattice_.n_neurons, d_in, self.n_outputs_)

    def _params(self) -> dict[str, Any]:
        """``get_params(deep=False)`` without inspecting ``__init__``'s signature each fit."""
        cls = type(self)
        names = _PARAM_NAMES.get(cls)
        if names is None:
            names = _PARAM_NAMES[cls] = tuple(cls._get_param_names())
        return {name: getattr(self, name) for name in names}

    def _store(self, W: np.ndarray, d_in: int) -> None:
        self.weights_in_ = np.ascontiguousarray(W[:, :d_in])
        self.weights_out_ = np.ascontiguousarray(W[:, d_in:])

    def _after_training(
        self, X: np.ndarray, XY: np.ndarray | None = None, prepared: BatchSearch | None = None
    ) -> None:
        """Training-set statistics: quantisation error and the local subspaces.

        The final winner pass skips the lattice blocks that cannot win (the same winners,
        so the same statistics). After a batch run (``prepared``) it searches the joined
        training array ``XY`` in place and reuses the run's search when the metric is the
        training one (:func:`vqtam.som.train.final_winners`; issue 18: ``fit`` within 1.15x
        of ``train_batch``)."""
        if prepared is not None and XY is not None and len(X) > FEW_ROWS:
            active, mask_w = self._input_metric()
            W = np.hstack([self.weights_in_, self.weights_out_])
            win, d2 = final_winners(W, XY, active, mask_w, self.lattice_, prepared)
        else:
            win, d2 = self._winners(X, prune=True)
        if self.output_.reads_inputs:  # its compiled statistics take C-contiguous inputs
            X = np.ascontiguousarray(X)
        self.quantization_error_ = float(np.mean(np.sqrt(d2)))
        self.output_.finish(X, win, self.weights_in_, self.lattice_)
