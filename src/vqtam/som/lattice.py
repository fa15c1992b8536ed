"""Lattices: where the neurons sit in the output array (the r_i of eq. 2).

The paper uses 50 neurons with sigma0 = 25, i.e. a neighbourhood as wide as half the map at the
start, which suggests a 1-D chain; 2-D rectangular and hexagonal arrays are offered as well.
Positions are in lattice units: neighbouring neurons are at distance 1 in every topology.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .._validation import check_choice, check_int, describe

__all__ = ["TOPOLOGIES", "Lattice", "make_lattice"]

#: Names accepted for ``topology``.
TOPOLOGIES = ("chain", "rect", "hex")


@dataclass(frozen=True)
class Lattice:
    """Neuron positions and their squared lattice distances.

    Attributes
    ----------
    shape : tuple of int
        ``(n_neurons,)`` for a chain, ``(rows, cols)`` for a 2-D array.
    topology : str
        ``"chain"``, ``"rect"`` or ``"hex"``.
    positions : ndarray, shape (n_neurons, 2)
        r_i of eq. 2 in lattice units (row-major order for 2-D arrays; a chain lies on y = 0).
    sq_distances : ndarray, shape (n_neurons, n_neurons)
        ||r_i - r_j||^2, the argument of the neighbourhood function.
    """

    shape: tuple[int, ...]
    topology: str
    positions: np.ndarray
    sq_distances: np.ndarray

    @property
    def n_neurons(self) -> int:
        """Number of neurons."""
        return int(self.positions.shape[0])

    def __reduce__(self):
        # A pickle holds the recipe, not the (n_neurons, n_neurons) distances: 8 MB for a
        # 1000-neuron chain, rebuilt (and cached) by make_lattice on load.
        return (make_lattice, (self.shape, self.topology))

    def are_neighbours(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """True where neurons ``i`` and ``j`` are adjacent (distance 1) on the lattice."""
        return np.abs(self.sq_distances[i, j] - 1.0) < 1e-9


def make_lattice(shape: int | tuple[int, ...], topology: str = "chain") -> Lattice:
    """Build a lattice (cached: lattices are immutable, with read-only arrays).

    Parameters
    ----------
    shape : int or tuple of int
        Number of neurons of a chain, or ``(rows, cols)`` of a 2-D array. A 2-D ``shape`` with
        ``topology="chain"`` is an error; an int with a 2-D topology means one row.
    topology : {"chain", "rect", "hex"}
        Chain: neuron i at (i, 0). Rect: neuron (r, c) at (c, r). Hex: odd rows shifted by 1/2
        and rows sqrt(3)/2 apart, so that each inner neuron has six neighbours at distance 1.

    Returns
    -------
    Lattice
    """
    check_choice(topology, "topology", TOPOLOGIES)
    if isinstance(shape, list):
        shape = tuple(shape)
    try:
        return _make_lattice(shape, topology)
    except TypeError:  # an unhashable shape: let the checks below name the problem
        return _make_lattice.__wrapped__(shape, topology)


@functools.lru_cache(maxsize=64)
def _make_lattice(shape, topology: str) -> Lattice:
    if isinstance(shape, (tuple, list)):
        dims = tuple(check_int(s, "n_neurons (lattice shape) entry", minimum=1) for s in shape)
        if len(dims) not in (1, 2):
            raise ValueError(
                f"n_neurons: the lattice shape must have 1 or 2 entries, got {describe(shape)}"
            )
    else:
        dims = (check_int(shape, "n_neurons", minimum=1),)
    if topology == "chain":
        if len(dims) == 2 and min(dims) != 1:
            raise ValueError(
                f"topology 'chain' needs a 1-D shape, got {dims}; use 'rect' or 'hex' for 2-D"
            )
        n = int(np.prod(dims))
        positions = np.column_stack([np.arange(n, dtype=float), np.zeros(n)])
        dims = (n,)
    else:
        rows, cols = dims if len(dims) == 2 else (1, dims[0])
        r, c = np.divmod(np.arange(rows * cols), cols)
        x = c.astype(float)
        y = r.astype(float)
        if topology == "hex":
            x = x + 0.5 * (r % 2)
            y = y * (np.sqrt(3.0) / 2.0)
        positions = np.column_stack([x, y])
        dims = (rows, cols)
    diff = positions[:, None, :] - positions[None, :, :]
    sq = np.einsum("ijk,ijk->ij", diff, diff)
    # Snap rounding noise of the hexagonal layout so that neighbours are exactly at 1.
    sq = np.where(np.abs(sq - np.rint(sq)) < 1e-12, np.rint(sq), sq)
    positions.setflags(write=False)
    sq.setflags(write=False)
    return Lattice(shape=dims, topology=topology, positions=positions, sq_distances=sq)
