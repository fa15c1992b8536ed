r"""Local linear outputs on the map: LLM (per-neuron matrices) and KSOM (K-nearest prototypes).

Plain VQTAM answers with the output part of one neuron (eq. 10), so its resolution is bounded
by the number of neurons. The local models interpolate:

- **LLM** (Walter & Ritter's local linear map on the SOM; the VQTAM-LLM of Barreto & Araujo,
  IEEE TNN 15(5), 2004, doi:10.1109/TNN.2004.832825): every neuron carries a matrix A_i and

  .. math:: \hat{y} = w^{out}_{i^*} + A_{i^*} (x^{in} - w^{in}_{i^*}),

  learned together with the map by a normalised LMS rule in the same neighbourhood:

  .. math:: \Delta A_i = \eta(t) h(i^*, i; t) \frac{[x^{out} - w^{out}_i - A_i \delta_i]
            \delta_i^T}{\|\delta_i\|^2 + \epsilon}, \qquad \delta_i = x^{in} - w^{in}_i.

- **KSOM** (Souza & Barreto's local model on the K winning prototypes): a ridge least-squares
  affine model fitted, for each query, to the (w_in, w_out) pairs of its K nearest neurons.

**Stabilised rollouts: the manifold projection.** Fed back on itself, a local linear model of
a smooth trajectory extrapolates (for a delay line A is close to [2I, -I], a marginally
unstable recursion), so small errors grow and a free rollout drifts off the path; the training
data say nothing about what should happen off the path. With ``projection="manifold"`` the
input is first projected onto the training data's own local subspace at the winner: through
the centroid c_i of the inputs the neuron won, along the principal directions of the inputs won
by it and its lattice neighbours, as many as explain all but 1 % of their variance (one
direction along a single trajectory; a bundle of demonstrations keeps its spread),

.. math:: \tilde{x} = c_{i^*} + U_{i^*} U_{i^*}^T (x^{in} - c_{i^*}),

so that the position *along* the learned trajectory is kept and deviations *across* it are
dropped instead of amplified. On clean inputs it costs the sag of the trajectory inside one
neuron's cell. This is our addition (in the spirit of Ritter's parametrised SOM and of local
PCA); ``projection="none"`` gives the models as published.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .kernels import _argmin_keys, _move, _sq_dist
from .lattice import Lattice
from .principal import principal_directions

__all__ = [
    "PROJECTIONS",
    "RESIDUAL_VARIANCE",
    "ksom_predict",
    "llm_predict",
    "llm_train_online",
    "manifold_anchors",
    "project",
]

#: Names accepted for ``projection``.
PROJECTIONS = ("manifold", "none")


#: A local subspace keeps the fewest principal directions that leave at most this fraction of
#: the local variance of the training inputs unexplained (thin data: 1 direction along a single
#: trajectory; a bundle of demonstrations keeps its spread across them).
RESIDUAL_VARIANCE = 0.01


def manifold_anchors(
    X: np.ndarray, winners: np.ndarray, weights_in: np.ndarray, lattice: Lattice
) -> tuple[np.ndarray, np.ndarray]:
    """Local subspaces of the training inputs at every neuron (for ``projection="manifold"``).

    Parameters
    ----------
    X : ndarray, shape (n_samples, d_in)
        Training inputs x_in.
    winners : ndarray of int, shape (n_samples,)
        Their winners (eq. 6).
    weights_in : ndarray, shape (n_neurons, d_in)
    lattice : Lattice

    Returns
    -------
    centres : ndarray, shape (n_neurons, d_in)
        c_i: mean of the inputs neuron i wins (w_in_i for a neuron that wins none).
    bases : ndarray, shape (n_neurons, d_in, r_max)
        Orthonormal columns: the leading principal directions of the inputs won by i and its
        lattice neighbours (of the neighbours' prototypes when they win fewer than two), as
        many as leave at most :data:`RESIDUAL_VARIANCE` of their variance unexplained; unused
        columns are zero.
    """
    n, d = weights_in.shape
    counts = np.bincount(winners, minlength=n)
    sums = np.zeros((n, d))
    np.add.at(sums, winners, X)
    centres = weights_in.copy()
    won = counts > 0
    centres[won] = sums[won] / counts[won, None]
    near = lattice.sq_distances <= 1.0 + 1e-9
    member = near[:, winners]  # (n_neurons, n_samples): sample won by i or a neighbour
    directions: list[np.ndarray] = []
    for i in range(n):
        pts = X[member[i]]
        if len(pts) < 2:
            pts = weights_in[near[i]]
        D = pts - pts.mean(axis=0)
        if not np.any(D):
            directions.append(np.zeros((0, d)))
            continue
        # fixed-order Jacobi, not LAPACK's SVD: the same bits on every CPU (issue 20)
        directions.append(principal_directions(D, RESIDUAL_VARIANCE))
    r_max = max(1, max(len(v) for v in directions))
    bases = np.zeros((n, d, r_max))
    for i, v in enumerate(directions):
        bases[i, :, : len(v)] = v.T
    return centres, bases


def llm_train_online(WT, A, X, d_in, order, eta, sigma, lat_sq, active, mask_w, code, eps):
    """Online VQTAM training (eqs. 6-8) plus the normalised-LMS update of the local maps A.

    Parameters
    ----------
    WT : ndarray, shape (d_in + d_out, n_neurons)
        Transposed weights, updated in place.
    A : ndarray, shape (n_neurons, d_out, d_in)
        Local matrices, updated in place.
    X : ndarray, shape (n_samples, d_in + d_out)
    d_in : int
    order, eta, sigma, lat_sq, active, mask_w, code
        As :func:`vqtam.som.kernels.online_train`.
    eps : float
        Regulariser of the normalisation, units of x_in squared.

    The scratch is made here and passed to the compiled loop (:func:`_llm_train_online`), as
    for :func:`vqtam.som.kernels.online_train`: no allocation or view compiles in the kernel.
    """
    n = WT.shape[1]
    dist = np.empty(n)
    d_out = WT.shape[0] - d_in
    _llm_train_online(
        WT, A, X, int(d_in), order, eta, sigma, lat_sq, active, mask_w, int(code), float(eps),
        dist, dist.view(np.int64), np.empty(n), np.empty(d_in), np.empty(d_out),
    )  # fmt: skip


@njit(cache=True, nogil=True)
def _llm_train_online(  # pragma: no cover - compiled
    WT, A, X, d_in, order, eta, sigma, lat_sq, active, mask_w, code, eps, dist, dist_bits, h,
    delta, err,
):  # fmt: skip
    """The loop of :func:`llm_train_online`; ``dist_bits`` is ``dist`` viewed as int64."""
    d, n = WT.shape
    d_out = d - d_in
    for t in range(order.shape[0]):
        j = order[t]
        _sq_dist(WT, X, j, active, mask_w, dist)  # eq. 6, as the plain kernel
        win = _argmin_keys(dist_bits)
        s2 = sigma[t] * sigma[t]
        two_s2 = 2.0 * s2
        lo = n
        hi = n - n  # an int64, not the literal 0 (which would compile _move once more)
        for i in range(n):
            r2 = lat_sq[win, i]
            if code == 0 and two_s2 > 0.0:
                h[i] = eta[t] * np.exp(-r2 / two_s2)
            else:
                inside = r2 == 0.0 or (code == 1 and r2 <= s2)
                h[i] = eta[t] if inside else 0.0
            if h[i] != 0.0:
                lo = min(lo, i)
                hi = i + 1
        for i in range(lo, hi):  # normalised LMS on the local maps, before the map moves
            if h[i] == 0.0:
                continue
            norm2 = eps
            for k in range(d_in):
                delta[k] = X[j, k] - WT[k, i]
                norm2 += delta[k] * delta[k]
            for o in range(d_out):
                pred = WT[d_in + o, i]
                for k in range(d_in):
                    pred += A[i, o, k] * delta[k]
                err[o] = X[j, d_in + o] - pred
            g = h[i] / norm2
            for o in range(d_out):
                ge = g * err[o]
                for k in range(d_in):
                    A[i, o, k] += ge * delta[k]
        _move(WT, X, j, h, lo, hi)  # eqs. 7-8


def project(X: np.ndarray, centres: np.ndarray, bases: np.ndarray) -> np.ndarray:
    """x_tilde = c + U U^T (x - c) row by row; ``centres`` (n, d_in), ``bases`` (n, d_in, r)."""
    coef = np.einsum("nd,ndr->nr", X - centres, bases)
    return centres + np.einsum("ndr,nr->nd", bases, coef)


def llm_predict(
    X: np.ndarray,
    winners: np.ndarray,
    weights_in: np.ndarray,
    weights_out: np.ndarray,
    A: np.ndarray,
) -> np.ndarray:
    """LLM output y = w_out_i* + A_i* (x - w_in_i*).

    Parameters
    ----------
    X : ndarray, shape (n, d_in)
        Inputs (already projected, for ``projection="manifold"``).
    winners : ndarray of int, shape (n,)
    weights_in, weights_out, A
        The map and its local matrices (n_neurons, d_out, d_in).

    Returns
    -------
    ndarray, shape (n, d_out)
    """
    delta = X - weights_in[winners]
    return weights_out[winners] + np.einsum("nok,nk->no", A[winners], delta)


def ksom_predict(
    X: np.ndarray,
    winners: np.ndarray,
    dist: np.ndarray,
    weights_in: np.ndarray,
    weights_out: np.ndarray,
    k: int,
    ridge: float,
) -> np.ndarray:
    """KSOM output: ridge affine model on the K nearest prototypes of the query.

    Parameters
    ----------
    X : ndarray, shape (n, d_in)
        Inputs (already projected, for ``projection="manifold"``).
    winners : ndarray of int, shape (n,)
        Unused (kept for a uniform signature).
    dist : ndarray, shape (n, n_neurons)
        Distances of the queries to every neuron (masked metric of eq. 6).
    weights_in, weights_out : the map
    k : int
        Number of prototypes (capped at n_neurons).
    ridge : float
        Ridge weight, relative to the mean squared spread of the K input prototypes.

    Returns
    -------
    ndarray, shape (n, d_out)
    """
    del winners
    n_neurons = weights_in.shape[0]
    k = min(k, n_neurons)
    nearest = np.argsort(dist, axis=1, kind="stable")[:, :k]
    out = np.empty((len(X), weights_out.shape[1]))
    for q in range(len(X)):
        Wi = weights_in[nearest[q]]
        Wo = weights_out[nearest[q]]
        mu_i, mu_o = Wi.mean(axis=0), Wo.mean(axis=0)
        Xc, Yc = Wi - mu_i, Wo - mu_o
        lam = ridge * (np.mean(np.sum(Xc * Xc, axis=1)) + 1e-300)
        # dual ridge solution A = Yc^T (Xc Xc^T + lam I)^-1 Xc, k x k system
        G = Xc @ Xc.T + lam * np.eye(k)
        alpha = np.linalg.solve(G, Xc @ (X[q] - mu_i))
        out[q] = mu_o + Yc.T @ alpha
    return out
