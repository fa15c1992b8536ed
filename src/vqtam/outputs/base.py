r"""What every output of :class:`vqtam.VQTAM` provides: the contract of an output room.

The map (eqs. 5-8) is trained and searched by the estimator; *how the prediction is read off
it* is the output's job. Each output is one small object that the fitted estimator holds as
``estimator.output_``; adding an output means writing one module with one subclass of
:class:`Output` and listing it in :data:`vqtam.outputs.OUTPUTS`.

The contract (``from_params(params)`` builds a fresh one from the estimator's parameters; every
method receives what it needs; an output keeps only its own learned
state):

``start(n_neurons, d_in, d_out)``
    Reset the learned local state before training (e.g. the LLM's matrices A_i = 0).
``train_online(W, XY, order, eta, sigma, lattice, active, mask_w, neighborhood) -> W``
    Run the online iterations (eqs. 6-8) on the extended weights ``W`` (n_neurons, d_in +
    d_out); the default is the plain kernel, the LLM learns its matrices in the same pass.
``finish(X, winners, weights_in, lattice)``
    After training: statistics of the training inputs that prediction needs (the manifold
    projection's local subspaces).
``predict(X, winners, distances, weights_in, weights_out) -> Y``
    Outputs (n, d_out) for validated inputs X (n, d_in) with their winners (eq. 6);
    ``distances()`` gives the (n, n_neurons) distance matrix on demand (masked metric).
``pack_fastpath(weights_in, weights_out) -> FastSection``
    This output's section of the compiled fast path's buffer (:mod:`vqtam.fastpath`): the
    kernel's output code, the header entries ``(r, K, ridge)`` and the flat float64 *tail*
    that follows w^out in the buffer (its layout is the one the kernel of that code reads;
    see the layout table in :mod:`vqtam.fastpath`).
``arrays()`` / ``load(arrays, n_neurons, d_in, d_out)``
    The learned state as named arrays for :mod:`vqtam.io`, and back (shapes checked).
"""

from __future__ import annotations

from typing import Any, ClassVar, NamedTuple

import numpy as np

from ..som.train import train_online

__all__ = ["FastSection", "Output"]


class FastSection(NamedTuple):
    """One output's part of the fast path's buffer (see :mod:`vqtam.fastpath`).

    Attributes
    ----------
    mode : int
        Output code of the kernel (``fastpath.WINNER``, ``AFFINE`` or ``KSOM``).
    r : int
        Columns of the local bases (0: no projection).
    k : int
        K of the K-nearest-prototype model (0 otherwise).
    ridge : float
        Ridge weight of the KSOM solve (0 otherwise).
    tail : ndarray, shape (n_tail,)
        The flat float64 section that follows w^out in the buffer.
    """

    mode: int
    r: int
    k: int
    ridge: float
    tail: np.ndarray

    @property
    def header(self) -> np.ndarray:
        """Buffer entries [7:11]: mode, r, K, ridge."""
        return np.array([self.mode, self.r, self.k, self.ridge], dtype=np.float64)


class Output:
    """Base output: the plain online kernel, nothing learned beyond the map."""

    #: The name accepted by ``VQTAM(output=...)``.
    name: ClassVar[str] = ""
    #: Whether the output can follow batch training (the LLM learns with the online rule).
    supports_batch: ClassVar[bool] = True
    #: Whether :meth:`finish` reads the training inputs (they are then passed C-contiguous).
    reads_inputs: ClassVar[bool] = False

    @classmethod
    def from_params(cls, params: dict[str, Any]) -> Output:
        """A fresh output from the estimator's (validated) parameters."""
        return cls()

    def start(self, n_neurons: int, d_in: int, d_out: int) -> None:
        """Reset the learned local state before training."""

    def train_online(self, W, XY, order, eta, sigma, lattice, active, mask_w, neighborhood):
        """Online training iterations (eqs. 6-8); returns the updated weights."""
        return train_online(W, XY, order, eta, sigma, lattice, active, mask_w, neighborhood)

    def finish(self, X, winners, weights_in, lattice) -> None:
        """Statistics of the training inputs needed at prediction time (none here)."""

    def predict(self, X, winners, distances, weights_in, weights_out) -> np.ndarray:
        """Outputs (n, d_out) for validated inputs X (n, d_in) and their winners."""
        raise NotImplementedError

    def pack_fastpath(self, weights_in, weights_out) -> FastSection:
        """This output's section of the fast path's buffer."""
        raise NotImplementedError

    def arrays(self) -> dict[str, np.ndarray]:
        """The learned local state as named arrays (for saving)."""
        return {}

    def load(self, arrays: dict[str, Any], n_neurons: int, d_in: int, d_out: int) -> None:
        """Restore the learned local state from :meth:`arrays`' output."""


def checked(arrays: dict[str, Any], key: str, shape: tuple) -> np.ndarray:
    """``arrays[key]`` as contiguous float64 of the given shape (None entries: any size)."""
    if key not in arrays:
        raise ValueError(f"model file is inconsistent: the array {key!r} is missing")
    a = np.ascontiguousarray(arrays[key], dtype=np.float64)
    if a.ndim != len(shape) or any(
        s is not None and s != t for s, t in zip(shape, a.shape, strict=True)
    ):
        raise ValueError(f"model file is inconsistent: {key} of shape {a.shape}, expected {shape}")
    return a
