"""The machinery of a claim: named numbers in, a verdict by an ordered table of cases out.

A claim is defined by a :class:`ClaimSpec`: a function that reads the study's tables and
returns the claim's *named numbers* (a flat dict), an ordered tuple of :class:`Case` (the
first case whose test holds on the numbers gives the verdict) and text *templates*
(``str.format`` over the numbers and :data:`THRESHOLDS`). The rule printed in the report is
built from the same cases, so the printed rule is the applied rule.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "CLAIMS",
    "THRESHOLDS",
    "VERDICTS",
    "Case",
    "Claim",
    "ClaimSpec",
    "evaluate",
    "register",
    "spec",
]

#: The legal verdicts. "not tested": this run has no records for the claim (a grid left
#: out); "not testable": the study cannot test the claim as the paper means it (e.g. a
#: baseline that declares itself unable to stand for the publications' method).
VERDICTS = ("reproduced", "partly", "not reproduced", "not tested", "not testable")

#: Every threshold a rule uses, by name; the templates can cite them (``{RELIABLE:.0%}``).
THRESHOLDS: dict[str, float] = {}

#: The registered claims, in report order: by number, then suffix (C1, C1p, C2, ..., C4b,
#: C10), whatever the order of registration (see :func:`register`).
CLAIMS: list[ClaimSpec] = []


@dataclass(frozen=True)
class Case:
    """One row of a claim's rule table: ``verdict`` if ``test(numbers)`` holds.

    Attributes
    ----------
    verdict : str
        One of :data:`VERDICTS`.
    when : str
        The condition in words: a template over the numbers and :data:`THRESHOLDS`.
    test : callable, numbers -> bool
    says : str
        What the verdict means here, one clause (template); shown with the verdict.
    """

    verdict: str
    when: str
    test: Callable[[Mapping[str, Any]], bool]
    says: str = ""

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"Case.verdict must be one of {VERDICTS}, got {self.verdict!r}")


@dataclass(frozen=True)
class ClaimSpec:
    """A claim of the paper and the rule that judges it.

    Attributes
    ----------
    id : str
        ``"C1"``, ``"C4b"``, ...
    statement, source, experiment : str
        The claim as the paper makes it, where in the paper, the experiment(s) testing it.
    numbers : callable, (tables, settings) -> dict
        The named numbers (degrees where angles; strings allowed for ready-made lists).
    cases : tuple of Case
        Tried in order; the first that holds gives the verdict.
    otherwise : str
        The verdict when no case holds.
    measured : str
        Template: the figures behind the verdict, one line.
    details : str
        Template: what else the numbers say.
    needs : tuple of str
        Tables that must hold records, else the verdict is "not tested".
    protocol : str
        Template: the teaching protocol (or other condition) the verdict holds under.
    otherwise_says : str
        Template: what the ``otherwise`` verdict means.
    """

    id: str
    statement: str
    source: str
    experiment: str
    numbers: Callable[[dict, Any], dict]
    cases: tuple[Case, ...]
    otherwise: str
    measured: str
    details: str = ""
    needs: tuple[str, ...] = ()
    protocol: str = ""
    otherwise_says: str = ""

    def __post_init__(self) -> None:
        if self.otherwise not in VERDICTS:
            raise ValueError(
                f"ClaimSpec.otherwise must be one of {VERDICTS}, got {self.otherwise!r}"
            )

    def rule_text(self, values: Mapping[str, Any] | None = None) -> str:
        """The rule in words, built from the cases ("V if A; W if B; X otherwise")."""
        v = _Values(values or {})
        parts = [f"{c.verdict} if {c.when.format_map(v)}" for c in self.cases]
        parts.append(f"{self.otherwise} otherwise")
        text = "; ".join(parts) + "."
        return text[0].upper() + text[1:]

    def judge(self, values: Mapping[str, Any]) -> tuple[str, str]:
        """(verdict, what it says) for these numbers: the first case that holds."""
        for c in self.cases:
            if c.test(values):
                return c.verdict, c.says
        return self.otherwise, self.otherwise_says


@dataclass
class Claim:
    """One claim of the paper and what the study measured about it (an evaluated spec).

    Attributes
    ----------
    id, statement, source, experiment : str
    rule : str
        How the verdict is computed (thresholds included), from the spec's cases.
    measured : str
        The figures behind the verdict, one line.
    verdict : str
        One of :data:`VERDICTS`.
    details : str
    numbers : dict
        The named numbers (degrees where angles).
    reading : str
        What the verdict means here (e.g. how memory 1 fails).
    protocol : str
        The teaching protocol (or other condition) the verdict holds under.
    stability : dict
        The verdict's stability over seed resamples
        (:meth:`vqtam.study.claims.stability.Stability.as_dict`; empty until measured).
    """

    id: str
    statement: str
    source: str
    experiment: str
    rule: str
    measured: str
    verdict: str
    details: str = ""
    numbers: dict[str, Any] = field(default_factory=dict)
    reading: str = ""
    protocol: str = ""
    stability: dict[str, Any] = field(default_factory=dict)


class _Values(dict):
    """Numbers then thresholds for ``str.format_map``; a missing name reads ``?``."""

    def __init__(self, values: Mapping[str, Any]) -> None:
        super().__init__({**THRESHOLDS, **values})

    def __missing__(self, key: str) -> Any:
        return _Missing()


class _Missing:
    def __format__(self, spec: str) -> str:
        return "?"


def register(spec: ClaimSpec, thresholds: Mapping[str, float] | None = None) -> ClaimSpec:
    """Add a claim to :data:`CLAIMS` (replacing one with the same id) and its thresholds."""
    if not isinstance(spec, ClaimSpec):
        raise TypeError(f"spec must be a ClaimSpec, got {type(spec).__name__}")
    THRESHOLDS.update(thresholds or {})
    CLAIMS[:] = sorted([c for c in CLAIMS if c.id != spec.id] + [spec], key=_order)
    return spec


def spec(claim_id: str) -> ClaimSpec:
    """The registered :class:`ClaimSpec` with this id."""
    for s in CLAIMS:
        if s.id == claim_id:
            return s
    raise ValueError(f"claim_id must be one of {[s.id for s in CLAIMS]}, got {claim_id!r}")


def _order(spec: ClaimSpec) -> tuple[int, str]:
    """Sort key of a claim id: ``"C4b"`` -> (4, "b"); ids without a number go last."""
    import re

    m = re.fullmatch(r"C(\d+)(.*)", spec.id)
    return (int(m.group(1)), m.group(2)) if m else (10**9, spec.id)


def evaluate(spec: ClaimSpec, tables: dict, settings: Any) -> Claim:
    """Measure, judge and word one claim."""
    missing = [t for t in spec.needs if not tables.get(t)]
    if missing:
        return Claim(
            id=spec.id,
            statement=spec.statement,
            source=spec.source,
            experiment=spec.experiment,
            rule=spec.rule_text(),
            measured=f"this run has no records of {', '.join(missing)}",
            verdict="not tested",
        )
    values = spec.numbers(tables, settings)
    verdict, says = spec.judge(values)
    v = _Values(values)
    return Claim(
        id=spec.id,
        statement=spec.statement,
        source=spec.source,
        experiment=spec.experiment,
        rule=spec.rule_text(values),
        measured=spec.measured.format_map(v),
        verdict=verdict,
        details=spec.details.format_map(v),
        numbers={k: val for k, val in values.items() if not k.startswith("_")},
        reading=says.format_map(v),
        protocol=spec.protocol.format_map(v),
    )
