"""The settings of the study's own experiments, E8 and E9: what each runs, and its check.

:class:`E8Settings` and :class:`E9Settings` are fields of :class:`vqtam.study.StudySettings`
(``e8``, ``e9``) and the arguments of :func:`vqtam.study.experiments.e8_stretch.run_e8` and
:func:`vqtam.study.experiments.e9_recovery.run_e9` (which re-export them). They live one floor
below both, with the names their checks validate against (:data:`GEOMETRIES`,
:data:`PROTOCOLS`, :data:`LAP`), so the study's settings need no experiment and the experiments
read their settings from here.
"""

from __future__ import annotations

from dataclasses import dataclass

from .._validation import check_int, check_real

__all__ = ["GEOMETRIES", "LAP", "PROTOCOLS", "E8Settings", "E9Settings"]

#: E8's planes in the PUMA's workspace: name -> (centre (m), stretch direction, lobe direction)
#: (drawn by :mod:`vqtam.study.experiments.e8_paths`).
GEOMETRIES: dict[str, tuple[tuple[float, float, float], tuple, tuple]] = {
    "vertical": ((0.55, -0.15, 0.45), (0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
    "horizontal": ((0.55, -0.15, 0.50), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    "sagittal": ((0.55, -0.15, 0.45), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
}

#: How E8's repeated stretch is taught: its recordings reused, or recorded at each pass.
PROTOCOLS = ("once", "each pass")

#: States of one lap of an eight (E9's runs must fit one).
LAP = 8


@dataclass(frozen=True)
class E8Settings:
    """What E8 runs.

    Attributes
    ----------
    stretches : tuple of int
        Stretch lengths L.
    geometries : tuple of str
        Keys of :data:`GEOMETRIES` (the planes of :mod:`vqtam.study.experiments.e8_paths`).
    n_seeds : int
        Seeds per geometry (teaching, training and plant noise from
        :func:`~vqtam.study.runner.protocol.unit_seeds`).
    extra_memories : int
        Memories 1 .. L + extra_memories are run (so L + 1 and at least one longer).
    lobe_states : int
        M, states of each lobe.
    spacing, lobe_width : float
        Distance between stretch states and half-width of a lobe, metres.
    protocols : tuple of str
        How the repeated stretch is taught (:data:`PROTOCOLS`): ``"once"`` (its recordings
        reused at the second pass: memories <= L then see identical windows and fail by
        construction) and ``"each pass"`` (recorded anew at the second pass, so memories <= L
        are really tried: the tracking noise may tell the passes apart). C8 is judged on
        ``"each pass"`` when it ran.
    """

    stretches: tuple[int, ...] = (1, 2, 3, 4)
    geometries: tuple[str, ...] = ("vertical", "horizontal", "sagittal")
    n_seeds: int = 4
    extra_memories: int = 2
    lobe_states: int = 3
    spacing: float = 0.09
    lobe_width: float = 0.25
    protocols: tuple[str, ...] = ("once", "each pass")

    @classmethod
    def quick(cls) -> E8Settings:
        """For ``--quick``: two geometries, one seed (8 cases, about 0.6 s of CPU)."""
        return cls(geometries=("vertical", "horizontal"), n_seeds=1)

    @classmethod
    def tiny(cls) -> E8Settings:
        """The smallest run that still judges the rule (tests)."""
        return cls(stretches=(1, 2), geometries=("vertical",), n_seeds=1, extra_memories=1)

    def check(self) -> E8Settings:
        """Validate; returns self."""
        for L in self.stretches:
            check_int(L, "stretches", minimum=1)
        for g in self.geometries:
            if g not in GEOMETRIES:
                raise ValueError(f"geometries must be among {sorted(GEOMETRIES)}, got {g!r}")
        check_int(self.n_seeds, "n_seeds", minimum=1)
        check_int(self.extra_memories, "extra_memories", minimum=1)
        check_int(self.lobe_states, "lobe_states", minimum=2)
        check_real(self.spacing, "spacing", low=0.0, low_open=True)
        check_real(self.lobe_width, "lobe_width", low=0.0, low_open=True)
        for p in self.protocols:
            if p not in PROTOCOLS:
                raise ValueError(f"protocols must be among {PROTOCOLS}, got {p!r}")
        return self


@dataclass(frozen=True)
class E9Settings:
    """What E9 runs.

    Attributes
    ----------
    perturbations_deg : tuple of float
        delta, the distance of each perturbed history row from the operator's start, degrees.
    n_seeds : int
        Seeds per eight (teaching, training and plant noise,
        :func:`~vqtam.study.runner.protocol.unit_seeds`).
    n_draws : int
        Random perturbation directions per seed.
    n_steps : int
        Setpoints per run (the last lap must fit: at least 8).
    rule_max_deg : float
        The verdict judges perturbations up to this size.
    """

    perturbations_deg: tuple[float, ...] = (2.0, 5.0, 10.0, 15.0, 20.0)
    n_seeds: int = 5
    n_draws: int = 2
    n_steps: int = 24
    rule_max_deg: float = 10.0

    @classmethod
    def quick(cls) -> E9Settings:
        """For ``--quick``: three sizes, one seed (8 runs per size and method)."""
        return cls(perturbations_deg=(2.0, 10.0, 20.0), n_seeds=1)

    @classmethod
    def tiny(cls) -> E9Settings:
        """The smallest run that still judges the rule (tests)."""
        return cls(perturbations_deg=(2.0, 20.0), n_seeds=1, n_draws=1, n_steps=16)

    def check(self) -> E9Settings:
        """Validate; returns self."""
        for d in self.perturbations_deg:
            check_real(d, "perturbations_deg", low=0.0)
        check_int(self.n_seeds, "n_seeds", minimum=1)
        check_int(self.n_draws, "n_draws", minimum=1)
        check_int(self.n_steps, "n_steps", minimum=LAP)
        check_real(self.rule_max_deg, "rule_max_deg", low=0.0)
        return self
