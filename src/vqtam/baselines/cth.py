r"""The Competitive and Temporal Hebbian (CTH) network of Barreto & Araújo, reconstructed.

CTH is the unsupervised network that learned and reproduced robot trajectories before VQTAM,
in simulation [1]_, [2]_, [3]_ and on a real PUMA 560 [4]_; the paper compares VQTAM with it in
its section 4. Its full equations are not in our paper, and the stored public material we could
search holds the abstracts of [1]_ - [4]_ but not their bodies. This module is therefore a
**reconstruction**. What follows says precisely which parts come from the publications and which
are ours; this text is meant to be quoted in the study report.

From the publications (their abstracts, and our paper's section 4)
-------------------------------------------------------------------
P1. Two sets of weights: competitive feedforward weights encode the individual states of a
    trajectory; lateral Hebbian weights encode their temporal order, learned with a
    *time-delayed* Hebbian rule ([1]_ - [4]_; our paper, difference (i)).
P2. Trajectories with repeated states (the crossing of an eight) and states shared between
    trajectories cause ambiguities in reproduction, resolved by temporal context information
    entering through context input units ([1]_ - [4]_).
P3. A repeated or shared state is kept as a single copy: the neurons that stored it are reused
    ([1]_, [3]_, [4]_).
P4. Neurons that have stored a state are disabled from further learning of other states
    ([2]_: "neurons disabled from learning").
P5. Redundancy: each state is encoded by more than one neuron, for robustness to noise and
    faults ([1]_, [3]_, [4]_).
P6. Recall is anticipative: the network determines the current state and recalls its successor
    ([1]_, [2]_); the successor's stored state is the next setpoint.
P7. Six training parameters to be determined by experimentation (our paper, difference (ii)).

From the task brief's summary of the publications, not verifiable in the stored text: the
context is made of a *fixed* context (which trajectory) and a *time-varying* context (the
recent past of the trajectory).

Our reconstruction (choices, not the publications' equations)
-------------------------------------------------------------
R1. Neuron i holds sensory weights w^s_i (one state), time-varying context weights w^c_i (the
    ``memory`` states that preceded it, newest first: a tapped delay line, so that ``memory``
    means what it means for VQTAM) and fixed-context weights f_i (one 0/1 entry per training
    trajectory the neuron serves).
R2. Training presents every state s(t) with its context c(t) = [s(t-1), ..., s(t-memory)],
    trajectory by trajectory, for ``n_epochs`` passes. Exclusion (P4): if no neuron that already
    stores a state lies within ``reuse_tolerance`` of s(t) (sensory distance), the K =
    ``redundancy`` lowest-indexed *free* neurons take the state on: their weights are set to
    [s(t); c(t)] (competitive learning with rate 1 at the first presentation, "imprinting") and
    they leave the pool of free neurons for good. Otherwise the state is a repeated or shared
    one (P3): the neurons within the tolerance compete on the distance to [s(t); c(t)], the K
    nearest win and learn with rate ``learning_rate`` times their output.
R3. Outputs of the K winners, ranked by distance: y_k = (K - k + 1) / K, k = 1..K (our choice).
R4. Time-delayed Hebbian rule (P1), bounded in [0, 1):
    m_ab <- m_ab + ``hebbian_rate`` y_a(t) y_b(t-1) (1 - m_ab), from every winner b of the
    previous state to every winner a of the current one; closed trajectories also link the
    last state to the first. No link crosses from one trajectory to the next.
R5. Recall from a history (memory, n_dims), i.e. the delay vector x = [s(t), ..., s(t-n+1)],
    in the two steps the publications name (P6), each through its own weights:
    (a) current state: the feedforward competitive weights alone. The K neurons whose
    sensory weights w^s are nearest to the current input s(t) win (Euclidean, ties to the
    lower index), with outputs y_k (R3). The context does not take part in this competition.
    (b) successor: the lateral weights carry the winners' outputs forward, u_a = sum_b m_ab
    y_b; every neuron with u_a > 0 is a candidate, and the context units decide among them
    (P2): the candidate whose context weights w^c are nearest to x (the context of the next
    state is the current delay vector) is chosen, ties to the larger lateral input, then the
    lower index; (c) the prediction is its sensory weights w^s. Without any candidate (the
    end of an open trajectory) the current winner's state is held.
    So the recalled state is always a learned successor of the state the sensory competition
    found: a wrong step can only come from step (a) (a noisy input nearer another state) or
    from step (b) choosing the wrong one of a state's learned successors.
R6. Fixed context: f_i is set for every trajectory a neuron is presented in. At recall it is a
    gate: with ``fixed_context=q`` only neurons serving trajectory q take part; with ``None``
    (the default) it is not used.
R7. The six parameters (P7) are *our* six: ``n_neurons``, ``redundancy``, ``learning_rate``,
    ``hebbian_rate``, ``reuse_tolerance``, ``n_epochs`` (:data:`TRAINING_PARAMETERS`, with a
    meaning each); the publications' count is six, but which six, and their symbols, we could
    not check, so the names are descriptive, and the study labels C7's CTH side "not
    testable" (``CTH.untestable_claims``).
R8. No random initialisation: with imprinting, which free neuron takes a state on changes no
    prediction, so random initial weights would only permute neuron indices.

What follows from R1 - R8 (stated so that no result is over-read): on a noise-free
trajectory, recall depends only on ``memory``, ``reuse_tolerance`` and whether ``n_neurons``
is large enough; ``learning_rate`` matters only where states are merged (repeated or shared
states within the tolerance, several demonstrations of one trajectory); ``hebbian_rate`` and
``n_epochs`` scale the lateral weights and do not change recall on the figure-eights; the K
copies of a state are identical, so redundancy protects against lost neurons but not against
input noise. On training windows the recall equals the look-up table's (both give the learned
successor). Off them it does not: the look-up table answers the successor of the stored
*window* nearest to the whole delay vector, CTH the learned successor of the *state* nearest
to s(t), chosen among that state's successors by the context (R5), so a noisy input can make
the two answer different states (``tests/test_baselines_cth.py`` builds such inputs). Memory 1
cannot tell the two successors of a crossing apart (their contexts are equal): the tie goes to
the first pass, so CTH stays in one lobe. VQTAM with memory 1 does not: the neuron that wins
at the crossing learns the blend of both successors, and the study's C1 measures no lobe
retraced (see the report's C1 row). Measured on the eights, the whole recall is one rule:
the recorded state nearest to s(t), its successor, the predecessor breaking the tie at the
crossing (:func:`vqtam.study.experiments.cth_rule.nearest_state_successor`; the study reports the
agreement on 1,600 noisy inputs beside C4b).

References
----------
.. [1] A. F. R. Araújo and G. A. Barreto, "Context in temporal sequence processing: a
   self-organizing approach and its application to robotics", IEEE Trans. Neural Networks
   13(1), 45-57, 2002.
.. [2] A. F. R. Araújo and G. A. Barreto, "A self-organizing context-based approach to the
   tracking of multiple robot trajectories", Applied Intelligence 17, 101-119, 2002.
.. [3] G. A. Barreto and A. F. R. Araújo, "Storage and recall of complex temporal sequences
   through a contextually guided self-organizing neural network", Proc. IEEE-INNS-ENNS
   IJCNN 2000, Como, vol. 3, 207-212.
.. [4] G. A. Barreto, A. F. R. Araújo, C. Dücker and H. Ritter, "A distributed robotic control
   system based on a temporal self-organizing neural network", IEEE Trans. Systems, Man and
   Cybernetics C 32(4), 347-357, 2002 (the PUMA 560 implementation; it names the network
   "competitive and temporal Hebbian (CTH)").
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from .._validation import check_fitted, check_int
from ..trajectory import prepare_sequences
from ._common import DelayLineModel, restore_sequences, sequences_state
from .cth_params import PARAMS, TRAINING_PARAMETERS, check_fixed_context, check_params
from .cth_recall import current_winners, recall, recall_set
from .cth_train import train

__all__ = ["CTH", "TRAINING_PARAMETERS"]


class CTH(DelayLineModel):
    """Competitive and Temporal Hebbian network (reconstruction; see the module docstring).

    The estimator holds the parameters (:mod:`~vqtam.baselines.cth_params`), trains through
    :func:`~vqtam.baselines.cth_train.train` (R2 - R4) and recalls through
    :mod:`~vqtam.baselines.cth_recall` (R5, R6).

    Parameters
    ----------
    memory : int, default=2
        Order of the tapped delay line, as for VQTAM: recall uses the last ``memory`` states
        and the time-varying context of a neuron holds the ``memory`` states before its own.
    n_neurons : int, default=50
        N, the number of neurons; each distinct state takes ``redundancy`` of them.
    redundancy : int, default=2
        K, neurons per stored state, and winners per competition (P5).
    learning_rate : float in (0, 1], default=0.5
        Competitive learning rate of neurons presented a state they already store (repeated or
        shared states, later epochs); the first presentation imprints the state (R2).
    hebbian_rate : float in (0, 1], default=0.5
        Rate of the time-delayed Hebbian rule of the lateral weights (R4).
    reuse_tolerance : float >= 0, default=1e-6
        Sensory distance (units of the states) within which a presented state counts as one
        already stored and reuses its neurons (P3); farther states take free neurons (P4).
    n_epochs : int, default=2
        Passes over the training trajectories.
    fixed_context : int or None, default=None
        Recall setting, not a training parameter: the training trajectory whose fixed context
        gates recall (R6); None does not use the fixed context.

    Attributes
    ----------
    weights_sensory_ : ndarray, shape (n_neurons, n_dims)
        w^s: the stored states (rows of free neurons are 0).
    weights_context_ : ndarray, shape (n_neurons, memory * n_dims)
        w^c: for each neuron the ``memory`` states before its own, newest first.
    fixed_context_weights_ : ndarray of bool, shape (n_neurons, n_sequences)
        f: which training trajectories each neuron serves.
    lateral_weights_ : ndarray, shape (n_neurons, n_neurons)
        m: ``lateral_weights_[a, b]`` is the strength from neuron b (state at t - 1) to neuron
        a (state at t).
    responsible_ : ndarray of bool, shape (n_neurons,)
        Neurons that store a state (excluded from taking on new states).
    n_states_stored_ : int
        Number of distinct states stored (each in ``redundancy`` neurons).
    n_dims_, start_histories_, training_sequences_, cyclic_
        As for :class:`vqtam.TrajectoryModel`.

    Examples
    --------
    >>> import numpy as np
    >>> from vqtam.baselines import CTH
    >>> t = np.linspace(0, 2 * np.pi, 9)[:-1]
    >>> circle = np.column_stack([np.cos(t), np.sin(t)])
    >>> net = CTH(memory=2).fit(circle, cyclic=True)
    >>> path = net.rollout(net.start_histories_[0], n_steps=8)
    >>> bool(np.allclose(path, np.roll(circle, -1, axis=0)))
    True
    """

    #: The training parameters to be chosen by experiment (R7), for the study's cost table.
    training_parameters: ClassVar[tuple[str, ...]] = PARAMS[:6]
    #: (name, one-line meaning) of each, the same six (:data:`TRAINING_PARAMETERS`).
    training_parameter_meanings: ClassVar[tuple[tuple[str, str], ...]] = TRAINING_PARAMETERS
    #: Their number: the paper's count for CTH is 6 (difference (ii)).
    n_training_parameters: ClassVar[int] = len(TRAINING_PARAMETERS)
    #: Claims of the study this reconstruction cannot test, with the reason (read by the
    #: claims table: their verdict is "not testable"). C4b (noise) stays testable: recall
    #: follows the published mechanisms (R5) and does not reduce to the look-up table.
    untestable_claims: ClassVar[dict[str, str]] = {
        "C7": "the CTH side cannot be counted: the publications say CTH has six training "
        "parameters but not (in the material we could read, their abstracts) which six, so "
        "our reconstruction's six (R7) were chosen to be six and cannot test the count; "
        "VQTAM's two (eta0, sigma0) are the paper's rule, which leaves out the map size and "
        "T",
    }

    def __init__(
        self,
        memory: int = 2,
        *,
        n_neurons: int = 50,
        redundancy: int = 2,
        learning_rate: float = 0.5,
        hebbian_rate: float = 0.5,
        reuse_tolerance: float = 1e-6,
        n_epochs: int = 2,
        fixed_context: int | None = None,
    ) -> None:
        self.memory = memory
        self.n_neurons = n_neurons
        self.redundancy = redundancy
        self.learning_rate = learning_rate
        self.hebbian_rate = hebbian_rate
        self.reuse_tolerance = reuse_tolerance
        self.n_epochs = n_epochs
        self.fixed_context = fixed_context

    def get_params(self) -> dict[str, Any]:
        """Constructor parameters (memory first)."""
        return {"memory": self.memory, **{p: getattr(self, p) for p in PARAMS}}

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"CTH({args})"

    # ------------------------------------------------------------------ training
    def fit(self, trajectories, cyclic: bool = False) -> CTH:
        """Store the states (feedforward weights) and their order (lateral weights).

        Parameters
        ----------
        trajectories : array_like, shape (n_states, n_dims), or list of such arrays
            States in time order (radians for joint angles). Each trajectory has its own fixed
            context; no lateral link crosses from one to the next.
        cyclic : bool, default=False
            Closed trajectories: the successor of the last state is the first. A last state
            equal to the first (as in the paper's eights) is a repeat, not a transition.

        Returns
        -------
        self

        Raises
        ------
        ValueError
            When ``n_neurons`` is too small to give every distinct state ``redundancy``
            neurons, and for invalid parameters or data.
        """
        memory, cyclic, seqs, training, starts = prepare_sequences(
            trajectories, self.memory, cyclic
        )
        p = check_params(self)
        check_fixed_context(self.fixed_context, len(training))
        w = train(seqs, memory, cyclic, len(training), p)
        self.weights_sensory_ = w.sensory
        self.weights_context_ = w.context
        self.fixed_context_weights_ = w.fixed_context
        self.lateral_weights_ = w.lateral
        self.responsible_ = w.responsible
        self.n_states_stored_ = w.n_states
        self.n_dims_ = training[0].shape[1]
        self.cyclic_ = cyclic
        self.start_histories_ = starts
        self.training_sequences_ = training
        self._recall_cache = None
        return self

    # ------------------------------------------------------------------ recall
    def _recall_set(self):
        """Neurons taking part in recall and their weights, cached per fixed context."""
        q = check_fixed_context(self.fixed_context, self.fixed_context_weights_.shape[1])
        redundancy = check_int(self.redundancy, "redundancy", minimum=1)
        key = (q, redundancy, id(self.lateral_weights_))
        cache = getattr(self, "_recall_cache", None)
        if cache is not None and cache[0] == key:
            return cache[1]
        rs = recall_set(self, q, redundancy)
        self._recall_cache = (key, rs)
        return rs

    def _predict_vectors(self, x_in: np.ndarray) -> np.ndarray:
        rs = self._recall_set()
        if rs.idx.size == 0:
            raise ValueError(
                f"no neuron serves fixed_context={self.fixed_context}; nothing to recall"
            )
        return recall(x_in, rs, self.n_dims_)

    def winner(self, history) -> int:
        """Index of the neuron that wins for the current state s(t) of a history (R5a)."""
        h = self._check_history(history)
        rs = self._recall_set()
        win, _ = current_winners(h[-1], rs.sensory, rs.y)
        return int(rs.idx[win[0]])

    def successors(self, neuron: int) -> np.ndarray:
        """Neurons the lateral weights lead to from ``neuron`` (positive weight), ascending."""
        check_fitted(self, "training_sequences_")
        neuron = check_int(neuron, "neuron", minimum=0)
        if neuron >= len(self.lateral_weights_):
            raise ValueError(
                f"neuron must be in 0 .. {len(self.lateral_weights_) - 1}, got {neuron}"
            )
        return np.flatnonzero(self.lateral_weights_[:, neuron] > 0.0)

    def novelty(self, history) -> float:
        """Distance of the current state s(t) to its winning neuron's sensory weights.

        Units of the states; 0 on every training state; the robot supervisor can stop
        reproduction when it grows.
        """
        h = self._check_history(history)
        rs = self._recall_set()
        _, d2 = current_winners(h[-1], rs.sensory, rs.y)
        return float(np.sqrt(d2[0]))

    # ------------------------------------------------------------------ persistence
    def _get_state(self) -> tuple[dict, dict]:
        check_fitted(self, "training_sequences_")
        meta, arrays = sequences_state(self)
        fixed = check_fixed_context(self.fixed_context, self.fixed_context_weights_.shape[1])
        meta["params"] = {**check_params(self), "fixed_context": fixed}  # plain JSON types
        meta["n_states_stored"] = int(self.n_states_stored_)
        arrays.update(
            weights_sensory=self.weights_sensory_,
            weights_context=self.weights_context_,
            fixed_context_weights=self.fixed_context_weights_.astype(np.uint8),
            lateral_weights=self.lateral_weights_,
            responsible=self.responsible_.astype(np.uint8),
        )
        return meta, arrays

    @classmethod
    def _from_state(cls, meta: dict, arrays: dict) -> CTH:
        model = cls(memory=int(meta["memory"]), **meta["params"])
        params = check_params(model)
        restore_sequences(model, meta, arrays)
        n, n_dims, memory = params["n_neurons"], model.n_dims_, model.memory
        shapes = {
            "weights_sensory": (n, n_dims),
            "weights_context": (n, memory * n_dims),
            "fixed_context_weights": (n, len(model.training_sequences_)),
            "lateral_weights": (n, n),
            "responsible": (n,),
        }
        for name, shape in shapes.items():
            if np.shape(arrays[name]) != shape:
                raise ValueError(
                    f"model file is inconsistent: {name} has shape {np.shape(arrays[name])}, "
                    f"expected {shape}"
                )
        model.weights_sensory_ = np.asarray(arrays["weights_sensory"], dtype=np.float64)
        model.weights_context_ = np.asarray(arrays["weights_context"], dtype=np.float64)
        model.fixed_context_weights_ = np.asarray(arrays["fixed_context_weights"]) != 0
        model.lateral_weights_ = np.asarray(arrays["lateral_weights"], dtype=np.float64)
        model.responsible_ = np.asarray(arrays["responsible"]) != 0
        model.n_states_stored_ = int(meta["n_states_stored"])
        model._recall_cache = None
        return model
