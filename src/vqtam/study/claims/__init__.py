"""The paper's claims as data: each a rule over named numbers, its wording a template.

Every verdict is one of :data:`VERDICTS` and comes out of the numbers of a
:class:`~vqtam.study.runner.run.StudyResult` through the rule printed with it; nothing is written
in
advance. A claim is a :class:`ClaimSpec`:

- ``numbers(tables, settings) -> dict``: the *named numbers* (degrees where angles). Names
  starting with ``_`` are ready-made text for the templates and stay out of numbers.json;
- ``cases``: an ordered tuple of :class:`Case` ``(verdict, when, test, says)``. The first
  case whose ``test(numbers)`` holds gives the verdict (``otherwise`` when none does);
  ``when`` words the condition, so the printed rule (:meth:`ClaimSpec.rule_text`) is built
  from the very table that is applied; ``says`` words what that verdict means here;
- ``measured``, ``details``, ``protocol``: ``str.format`` templates over the numbers and
  :data:`THRESHOLDS` (a missing name prints ``?``).

The table of claims (module: claims):

=====  ==================================================================  ===========
C1     memory 1 only half of the eight, memory 2 all of it (crossing once)   memory
C1p    the same, crossing recorded at each pass                              memory
C2     NRMSE very high for memory 1, flat from 2 (crossing once)              memory
C2p    the same, crossing recorded at each pass                              memory
C3     error grows gradually, slightly above noise-free                      noise
C4     VQTAM more robust to noise than the look-up table                     noise
C4b    VQTAM more tolerant to noise than CTH                                 noise
C5     bubble always lower than Gaussian                                     training
C6a    robust to changes of the robot                                        training
C6b    training settings need no fine tuning                                 training
C7     CTH 6 training parameters, VQTAM 2                                    parameters
C8     memory = length of a repeated stretch + 1 (generalised)               stretch
C9     back to the eight from a start off it                                 recovery
=====  ==================================================================  ===========

Adding a claim takes a numbers function and one :func:`register` call, e.g. in a new module
``claims/stretch.py`` imported by this file (any order: :data:`CLAIMS` stays sorted by id,
C1 < C1p < C2 < ... < C7 < C8)::

    from ._core import Case, ClaimSpec, register

    def c8_numbers(tables, settings):
        rows = tables["E8"]
        ok = sum(r["smallest_memory"] == r["stretch"] + 1 for r in rows)
        return {"n_ok": ok, "n": len(rows)}

    register(
        ClaimSpec(
            id="C8", statement="...", source="section 4", experiment="E8",
            numbers=c8_numbers,
            cases=(
                Case("reproduced", "the prediction holds for all {n} stretches",
                     lambda n: n["n_ok"] == n["n"]),
                Case("partly", "for at least half", lambda n: n["n_ok"] >= n["n"] / 2),
            ),
            otherwise="not reproduced",
            measured="smallest memory = stretch + 1 for {n_ok} of {n} stretches",
            needs=("E8",),           # "not tested" when the run has no E8 records
        ),
        {"SOME_THRESHOLD": 0.5},     # thresholds the templates may cite by name
    )

Test each rule at its boundaries by calling ``spec.judge(numbers)`` on hand-made numbers
(:func:`spec`), and the whole claim by :func:`evaluate_claims` on edited records.

Shared definitions: *the eight is reproduced* (``whole_eight``): the setpoints reach all 7
distinct states of the recorded eight, each from its predecessor on the eight
(:func:`vqtam.study.runner.protocol.measure`); *reliably*: in at least :data:`RELIABLE` of the
runs;
*significant*: a paired t-test (same eight, seed, teaching, training seed and noise) at 5 %,
and for every count of significant levels of a grid Holm-corrected across that grid.
"""

from __future__ import annotations

import importlib

from . import training  # noqa: F401 - registers C5, C6a, C6b
from ._core import CLAIMS, THRESHOLDS, VERDICTS, Case, Claim, ClaimSpec, evaluate, register, spec
from .memory import CHANCE_LEVEL, HALF_SHARE, PROTOCOLS, RELIABLE, failure_mode
from .noise import NOISE_SPACING_FRACTION, READINGS, SLIGHTLY_HIGHER
from .parameters import SIZE_OR_DURATION, parameter_counts

__all__ = [
    "CHANCE_LEVEL",
    "CLAIMS",
    "HALF_SHARE",
    "NOISE_SPACING_FRACTION",
    "PROTOCOLS",
    "READINGS",
    "RELIABLE",
    "SIZE_OR_DURATION",
    "SLIGHTLY_HIGHER",
    "THRESHOLDS",
    "VERDICTS",
    "Case",
    "Claim",
    "ClaimSpec",
    "evaluate_claims",
    "failure_mode",
    "parameter_counts",
    "register",
    "spec",
]


def evaluate_claims(result) -> list[Claim]:
    """Every registered claim with its verdict, from a
    :class:`~vqtam.study.runner.run.StudyResult`."""
    return [evaluate(s, result.tables, result.settings) for s in CLAIMS]


# The claims of the study's own experiments register after the paper's C1-C7, in this order.
for _module in ("stretch", "recovery"):  # C8 (E8), C9 (E9)
    importlib.import_module(f".{_module}", __name__)
