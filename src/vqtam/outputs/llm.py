r"""Local linear maps on the map (LLM): y = w_{i*}^out + A_{i*} (x_tilde - w_{i*}^in).

A_i is learned with the map by the normalised LMS rule of :func:`vqtam.som.local.
llm_train_online` (online training only); x_tilde is the manifold projection of x_in (or x_in
itself with ``projection="none"``). See :mod:`vqtam.som.local`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..som.local import llm_predict, llm_train_online
from ..som.neighborhood import neighborhood_code
from .base import FastSection, Output, checked
from .projection import Projection

__all__ = ["LLMOutput"]


class LLMOutput(Output):
    """Per-neuron local linear maps A_i (n_neurons, d_out, d_in).

    Parameters
    ----------
    projection : {"manifold", "none"}
    """

    name = "llm"
    supports_batch = False
    reads_inputs = True

    def __init__(self, projection: str = "manifold") -> None:
        self.projection = Projection(projection)
        self.local_maps: np.ndarray | None = None

    @classmethod
    def from_params(cls, params: dict[str, Any]) -> LLMOutput:
        return cls(params["projection"])

    def start(self, n_neurons: int, d_in: int, d_out: int) -> None:
        self.local_maps = np.zeros((n_neurons, d_out, d_in))

    def train_online(self, W, XY, order, eta, sigma, lattice, active, mask_w, neighborhood):
        d_in = self.local_maps.shape[2]
        WT = np.ascontiguousarray(W.T)
        centred = XY[:, :d_in] - XY[:, :d_in].mean(axis=0)
        eps = 1e-9 * float(np.mean(np.sum(centred * centred, axis=1))) + 1e-300
        llm_train_online(
            WT,
            self.local_maps,
            np.ascontiguousarray(XY),
            d_in,
            np.ascontiguousarray(order, dtype=np.int64),
            np.ascontiguousarray(eta),
            np.ascontiguousarray(sigma),
            np.ascontiguousarray(lattice.sq_distances),
            np.ascontiguousarray(active, dtype=np.int64),
            mask_w,
            neighborhood_code(neighborhood),
            eps,
        )
        return np.ascontiguousarray(WT.T)

    def finish(self, X, winners, weights_in, lattice) -> None:
        self.projection.fit(X, winners, weights_in, lattice)

    def predict(self, X, winners, distances, weights_in, weights_out) -> np.ndarray:
        X = self.projection(X, winners)
        return llm_predict(X, winners, weights_in, weights_out, self.local_maps)

    def pack_fastpath(self, weights_in, weights_out) -> FastSection:
        """Mode AFFINE: centres | bases | B | b | scratch, y = b_i + B_i U_i^T (x - c_i).

        y = w_out + A (x_tilde - w_in), x_tilde = c + U U^T (x - c)
          = [w_out + A (c - w_in)] + (A U) [U^T (x - c)]; without projection B = A, c = w_in.
        """
        from ..fastpath import AFFINE

        r, parts, centres = self.projection.pack(weights_in)
        A = self.local_maps
        b = weights_out + np.einsum("nok,nk->no", A, centres - weights_in)
        B = np.einsum("nok,nkr->nor", A, self.projection.bases) if r > 0 else A
        rr = r if r > 0 else A.shape[2]
        parts += [B.ravel(), b.ravel(), np.zeros(rr)]  # and the kernel's scratch
        return FastSection(AFFINE, r, 0, 0.0, np.concatenate(parts))

    def arrays(self) -> dict[str, np.ndarray]:
        return {"local_maps": self.local_maps, **self.projection.arrays()}

    def load(self, arrays: dict[str, Any], n_neurons: int, d_in: int, d_out: int) -> None:
        self.local_maps = checked(arrays, "local_maps", (n_neurons, d_out, d_in))
        self.projection.load(arrays, n_neurons, d_in)
