r"""K-nearest-prototype local model (KSOM): a ridge affine model on the K nearest neurons.

For each query the K neurons nearest to x_tilde on the whole input vector (the masked metric of
eq. 6 over every tap of the delay line) give K (w_in, w_out) pairs, and a ridge least-squares
affine model through them answers. Because the distance is taken on the whole delay vector, a
delay line whose taps tell the branches of a crossing apart (``lag`` of
:class:`vqtam.TrajectoryModel`) also keeps the K prototypes on one branch. See
:mod:`vqtam.som.local`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..som.local import ksom_predict
from .base import FastSection, Output
from .projection import Projection

__all__ = ["KSOMOutput"]


class KSOMOutput(Output):
    """Ridge affine model on the K nearest prototypes.

    Parameters
    ----------
    k_neighbors : int
    ridge : float
        Relative to the mean squared spread of the K input prototypes.
    projection : {"manifold", "none"}
    """

    reads_inputs = True

    name = "ksom"

    def __init__(self, k_neighbors: int = 12, ridge: float = 1e-3, projection="manifold"):
        self.k_neighbors = int(k_neighbors)
        self.ridge = float(ridge)
        self.projection = Projection(projection)

    @classmethod
    def from_params(cls, params: dict[str, Any]) -> KSOMOutput:
        return cls(params["k_neighbors"], params["ridge"], params["projection"])

    def finish(self, X, winners, weights_in, lattice) -> None:
        self.projection.fit(X, winners, weights_in, lattice)

    def predict(self, X, winners, distances, weights_in, weights_out) -> np.ndarray:
        X = self.projection(X, winners)
        return ksom_predict(
            X, winners, distances(X), weights_in, weights_out, self.k_neighbors, self.ridge
        )

    def pack_fastpath(self, weights_in, weights_out) -> FastSection:
        """Mode KSOM: centres | bases | w^in of every feature (n x d_in) | scratch."""
        from ..fastpath import KSOM, ksom_scratch

        r, parts, _ = self.projection.pack(weights_in)
        parts.append(np.asarray(weights_in, np.float64).ravel())
        (n, d_in), d_out = weights_in.shape, weights_out.shape[1]
        k = min(self.k_neighbors, n)
        parts.append(np.zeros(ksom_scratch(n, d_in, d_out, r, k)))  # the kernel's scratch
        return FastSection(KSOM, r, k, self.ridge, np.concatenate(parts))

    def arrays(self) -> dict[str, np.ndarray]:
        return self.projection.arrays()

    def load(self, arrays: dict[str, Any], n_neurons: int, d_in: int, d_out: int) -> None:
        self.projection.load(arrays, n_neurons, d_in)
