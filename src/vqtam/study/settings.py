"""The settings of the paper study: every grid, seed count and plant setting in one place.

:class:`StudySettings` is a frozen dataclass, so a run is described completely by one object
that the report prints. :meth:`StudySettings.default` is the full study (20 seeds),
:meth:`StudySettings.quick` the short one behind ``vqtam paper --quick``, and
:meth:`StudySettings.tiny` the smallest that still runs every experiment (for the tests).

Units: angles in the settings that a person types are in degrees and say so in their names
(``tracking_std_deg``, ``noise_variances_deg2``); everything computed is in radians.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any

from .._validation import check_choice, check_int, check_real
from .settings_beyond import E8Settings, E9Settings

__all__ = ["PAPER_MODEL", "RobotCondition", "StudySettings"]

#: The paper's settings (section 4): a 50-neuron map, eta0 = 0.9, sigma0 = 25, T = 5000, the
#: rectangular (bubble) neighbourhood the paper recommends, memory 2.
PAPER_MODEL: dict[str, Any] = {
    "memory": 2,
    "n_neurons": 50,
    "neighborhood": "bubble",
    "eta0": 0.9,
    "sigma0": 25.0,
    "n_iter": 5000,
}


@dataclass(frozen=True)
class RobotCondition:
    """One parametric change of the dynamic PUMA (E6).

    Attributes
    ----------
    name : str
        Short label, e.g. ``"payload 5 kg"``.
    params : tuple of (str, value)
        Keyword arguments of :class:`vqtam.robot.DynamicPuma` (``payload_kg``,
        ``mass_error_pct``, ``inertia_error_pct``, ``friction``).
    in_rule : bool
        Whether the condition is inside the range the C6 verdict covers (a change a PUMA 560
        may meet in service); the others are stress tests, reported but not judged.
    """

    name: str
    params: tuple[tuple[str, Any], ...] = ()
    in_rule: bool = True

    def kwargs(self) -> dict[str, Any]:
        """The parameters as a dict for :class:`vqtam.robot.DynamicPuma`."""
        return dict(self.params)


_ROBOT_CONDITIONS = (
    RobotCondition("nominal"),
    RobotCondition("payload 2.5 kg", (("payload_kg", 2.5),)),
    RobotCondition("payload 5 kg", (("payload_kg", 5.0),)),
    RobotCondition("payload 10 kg", (("payload_kg", 10.0),), in_rule=False),
    RobotCondition("link masses -20 %", (("mass_error_pct", -20.0),)),
    RobotCondition("link masses +20 %", (("mass_error_pct", 20.0),)),
    RobotCondition("friction (uncompensated)", (("friction", True),)),
)

#: Plants the robot conditions of E6 can run on (``vqtam paper --plant``).
ROBOT_PLANTS = ("dynamic", "mujoco")

#: The MuJoCo PUMA's extra condition: its drives derated to half the published torques.
TORQUE_CONDITION = RobotCondition("torque limits 50 %", (("torque_scale", 0.5),), in_rule=False)

#: One-at-a-time grids of the training parameters (E6); the paper's value is in each.
_TRAINING_GRID = (
    ("eta0", (0.1, 0.25, 0.45, 0.9, 1.0)),
    ("sigma0", (1.0, 5.0, 12.5, 25.0, 50.0)),
    ("n_neurons", (10, 25, 50, 100, 200)),
    ("n_iter", (500, 1000, 2500, 5000, 10000)),
)


@dataclass(frozen=True)
class StudySettings:
    """Everything that defines a run of the paper study.

    Attributes
    ----------
    n_seeds : int
        Seeds per eight: seed s gives the teaching noise, the training seed, the plant's
        tracking noise and the input noise of one run
        (:func:`vqtam.study.runner.protocol.unit_seeds`).
    base_seed : int
        Entropy of every seed sequence.
    tracking_std_deg : float
        Tracking noise of the kinematic PUMA, degrees per joint (teaching and reproduction).
    n_steps : int
        Setpoints per closed-loop reproduction on the kinematic PUMA (16 = two laps).
    model : tuple of (str, value)
        VQTAM settings of every experiment unless an experiment varies one (the paper's).
    memories : tuple of int
        Memory orders of E2 (E1 uses 1 and 2).
    noise_variances_deg2 : tuple of float
        Variances of the input noise of E3, deg^2 per component of the input vector.
    epochs : tuple of int
        Training epochs of E4 (n_iter = epochs x the number of training pairs).
    e5_epochs : tuple of int
        Epoch counts at which E5 shows the retrieved base-joint angle.
    training_grid : tuple of (str, tuple)
        One-at-a-time values of the training parameters (E6).
    training_rule_factor : float
        C6's rule judges the values within this factor of the paper's (2: from half to twice).
    tracking_grid_deg : tuple of float
        Tracking noise levels of E6, degrees per joint.
    tracking_rule_max_deg : float
        C6's rule judges tracking noise up to this level; above it is a stress test.
    robot_conditions : tuple of RobotCondition
        Parametric changes of the dynamic PUMA (E6).
    n_dynamic_seeds : int
        Seeds per eight in the dynamic runs of E6 (about 0.06 s each).
    dynamic_steps : int
        Setpoints per dynamic reproduction (8 = one lap).
    settle_time, move_fraction : float
        Of :class:`vqtam.robot.DynamicPuma` in E6 (seconds; fraction of the settle time
        during which the reference moves).
    settle_check : tuple of str
        Robot conditions rerun with the plant's default timing (1 s, 0.7) on seed 0 of the
        eight ``figure_eight`` to show that ``settle_time`` is long enough.
    plant : {"dynamic", "mujoco"}
        The plant of E6's robot conditions: :class:`vqtam.robot.DynamicPuma` or
        :class:`vqtam.robot.plants.mujoco.MujocoPuma` (see :meth:`with_plant`).
    cost_seeds : int
        Seeds per eight whose fits and steps are timed for E7.
    figure_eight : int
        Index of the eight drawn in the arm figures of E1 (0 = ``vertical_gerono``).
    each_pass : bool
        Also run E1/E2 with the crossing recorded at each pass (table ``E2_each_pass``).
    each_pass_memories : tuple of int, optional
        The memories of that second protocol (default: ``memories``; must hold 1 and 2).
    e3_readings : bool
        Also E3's open-loop one-step and delay-line readings (same draws).
    gaussian_sigma0s : tuple of float
        E4 also trains the Gaussian at these sigma0 (the bubble's radius stays the paper's
        sigma0 = 25): the width conventions of C5 (:data:`vqtam.study.claims.training.
        WIDTH_CONVENTIONS`: 14.43 = 25 / sqrt(3), the bubble's variance; 12.5 = 25 / 2, the
        bubble's radius at two Gaussian widths; 25 itself is the matched radius).
    gaussian_sigma0_epochs : tuple of int
        The epoch counts of those extra Gaussians (fewer than ``epochs``: below 10 epochs no
        map has learned the eight, measured, so C5 does not judge them).
    e8 : E8Settings
        E8, memory against the length of a repeated stretch
        (:mod:`vqtam.study.experiments.e8_stretch`).
    e9 : E9Settings
        E9, back to the eight from a wrong start (:mod:`vqtam.study.experiments.e9_recovery`).
    n_resamples : int
        Bootstrap resamples of the seeds behind each verdict's stability
        (:mod:`vqtam.study.claims.stability`; the measured records are reused, nothing reruns).
    """

    n_seeds: int = 20
    base_seed: int = 0
    tracking_std_deg: float = 0.5
    n_steps: int = 16
    model: tuple[tuple[str, Any], ...] = tuple(PAPER_MODEL.items())
    memories: tuple[int, ...] = (1, 2, 3, 4, 5, 6)
    noise_variances_deg2: tuple[float, ...] = (0, 1, 4, 10, 25, 50, 100, 200, 400, 900)
    epochs: tuple[int, ...] = (1, 2, 5, 10, 20, 50, 100, 200, 625)
    e5_epochs: tuple[int, ...] = (50, 625)
    training_grid: tuple[tuple[str, tuple], ...] = _TRAINING_GRID
    training_rule_factor: float = 2.0
    tracking_grid_deg: tuple[float, ...] = (0.0, 0.25, 0.5, 1.0, 2.0)
    tracking_rule_max_deg: float = 1.0
    robot_conditions: tuple[RobotCondition, ...] = field(default=_ROBOT_CONDITIONS)
    n_dynamic_seeds: int = 20
    dynamic_steps: int = 8
    settle_time: float = 0.3
    move_fraction: float = 0.6
    settle_check: tuple[str, ...] = ("nominal", "payload 10 kg")
    plant: str = "dynamic"
    cost_seeds: int = 5
    figure_eight: int = 0
    each_pass: bool = True
    each_pass_memories: tuple[int, ...] | None = None
    e3_readings: bool = True
    gaussian_sigma0s: tuple[float, ...] = (14.43, 12.5)
    gaussian_sigma0_epochs: tuple[int, ...] = (10, 20, 50, 100, 200, 625)
    e8: E8Settings = field(default_factory=E8Settings)
    e9: E9Settings = field(default_factory=E9Settings)
    n_resamples: int = 50

    # ------------------------------------------------------------------ presets
    @classmethod
    def default(cls, n_seeds: int | None = None) -> StudySettings:
        """The full study (20 seeds unless ``n_seeds`` is given)."""
        s = cls()
        return s if n_seeds is None else s.with_seeds(n_seeds)

    @classmethod
    def quick(cls, n_seeds: int | None = None) -> StudySettings:
        """``--quick``: 5 seeds, shorter grids, 1 dynamic seed; every experiment still runs."""
        s = cls(
            n_seeds=5,
            noise_variances_deg2=(0, 4, 25, 100, 400, 900),
            epochs=(1, 10, 50, 200, 625),
            training_grid=(
                ("eta0", (0.1, 0.45, 0.9, 1.0)),
                ("sigma0", (1.0, 12.5, 25.0, 50.0)),
                ("n_neurons", (10, 25, 50, 100)),
                ("n_iter", (500, 2500, 5000, 10000)),
            ),
            tracking_grid_deg=(0.0, 0.5, 1.0, 2.0),
            robot_conditions=tuple(
                c
                for c in _ROBOT_CONDITIONS
                if c.name in ("nominal", "payload 5 kg", "link masses +20 %", "payload 10 kg")
            ),
            n_dynamic_seeds=1,
            settle_check=("payload 10 kg",),
            cost_seeds=2,
            each_pass_memories=(1, 2, 3),
            gaussian_sigma0s=(12.5,),
            n_resamples=20,
            gaussian_sigma0_epochs=(50, 200, 625),
            e8=E8Settings.quick(),
            e9=E9Settings.quick(),
        )
        return s if n_seeds is None else s.with_seeds(n_seeds)

    @classmethod
    def tiny(cls) -> StudySettings:
        """The smallest run that still exercises every experiment (tests)."""
        return cls(
            n_seeds=2,
            n_steps=8,
            memories=(1, 2, 3),
            noise_variances_deg2=(0, 25),
            epochs=(5, 625),
            e5_epochs=(625,),
            training_grid=(("eta0", (0.45, 0.9)), ("n_neurons", (25, 50))),
            tracking_grid_deg=(0.5, 1.0),
            robot_conditions=(_ROBOT_CONDITIONS[0], _ROBOT_CONDITIONS[2]),
            n_dynamic_seeds=1,
            dynamic_steps=4,
            settle_time=0.2,
            settle_check=(),
            cost_seeds=1,
            gaussian_sigma0_epochs=(625,),
            n_resamples=5,
            e8=E8Settings.tiny(),
            e9=E9Settings.tiny(),
        )

    def with_seeds(self, n_seeds: int) -> StudySettings:
        """A copy with ``n_seeds`` seeds (dynamic and cost seeds capped at it)."""
        n = check_int(n_seeds, "n_seeds", minimum=1)
        return replace(
            self,
            n_seeds=n,
            n_dynamic_seeds=min(self.n_dynamic_seeds, n),
            cost_seeds=min(self.cost_seeds, n),
        )

    def with_plant(self, plant: str) -> StudySettings:
        """A copy whose robot conditions run on ``plant``.

        ``"mujoco"`` adds :data:`TORQUE_CONDITION` (a stress test) and uses the plant's own
        timing, 1 s per setpoint moving for 0.7 s: with the published torque limits the
        PUMA cannot make the eights' moves in the 0.18 s of the dynamic plant's 0.3 s
        setting (the motors saturate even on the nominal arm, and with 5 kg or half the
        torque it trips on following error on all four eights; measured).
        """
        check_choice(plant, "plant", ROBOT_PLANTS)
        if plant == self.plant:
            return self
        if plant == "dynamic":
            return replace(self, plant=plant)
        conditions = self.robot_conditions
        if conditions and TORQUE_CONDITION not in conditions:
            conditions = (*conditions, TORQUE_CONDITION)
        return replace(
            self,
            plant=plant,
            robot_conditions=conditions,
            settle_time=1.0,
            move_fraction=0.7,
            settle_check=(),
        )

    @property
    def plant_name(self) -> str:
        """The plant of E6's robot conditions as the report names it ("dynamic PUMA" or
        "MuJoCo PUMA")."""
        return "MuJoCo PUMA" if self.plant == "mujoco" else "dynamic PUMA"

    # ------------------------------------------------------------------ helpers
    def check(self) -> StudySettings:
        """Validate the fields that a user can set; returns self."""
        check_int(self.n_seeds, "n_seeds", minimum=1)
        check_int(self.base_seed, "base_seed", minimum=0)
        check_real(self.tracking_std_deg, "tracking_std_deg", low=0.0)
        check_int(self.n_steps, "n_steps", minimum=1)
        check_int(self.n_resamples, "n_resamples", minimum=0)
        check_int(self.n_dynamic_seeds, "n_dynamic_seeds", minimum=0)
        check_int(self.cost_seeds, "cost_seeds", minimum=0)
        if 1 not in self.memories or 2 not in self.memories:
            raise ValueError(f"memories must contain 1 and 2 (E1), got {self.memories}")
        if 0 not in self.noise_variances_deg2:
            raise ValueError("noise_variances_deg2 must contain 0 (the noise-free reference)")
        if self.each_pass_memories is not None and not {1, 2} <= set(self.each_pass_memories):
            raise ValueError(
                f"each_pass_memories must contain 1 and 2 (C1p), got {self.each_pass_memories}"
            )
        for ep in self.gaussian_sigma0_epochs:
            if ep not in self.epochs:
                raise ValueError(
                    f"gaussian_sigma0_epochs must be among epochs {self.epochs}, got {ep}"
                )
        for ep in self.e5_epochs:
            if ep not in self.epochs:
                raise ValueError(f"e5_epochs must be among epochs {self.epochs}, got {ep}")
        for name in self.settle_check:
            if name not in [c.name for c in self.robot_conditions]:
                raise ValueError(f"settle_check names an unknown robot condition {name!r}")
        if self.robot_conditions and self.robot_conditions[0].params:
            raise ValueError("the first robot condition must be the nominal robot (no params)")
        self.e8.check()
        self.e9.check()
        return self

    @property
    def model_params(self) -> dict[str, Any]:
        """The VQTAM settings as a dict (memory included)."""
        return dict(self.model)

    def describe(self) -> dict[str, Any]:
        """The settings as JSON-compatible values (for the report)."""
        out: dict[str, Any] = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if name == "model":
                value = dict(value)
            elif name == "training_grid":
                value = {k: list(v) for k, v in value}
            elif name in ("e8", "e9"):
                value = {
                    k: list(v) if isinstance(v, tuple) else v for k, v in asdict(value).items()
                }
            elif name == "robot_conditions":
                value = [{"name": c.name, **c.kwargs(), "in_rule": c.in_rule} for c in value]
            elif isinstance(value, tuple):
                value = list(value)
            out[name] = value
        return out
