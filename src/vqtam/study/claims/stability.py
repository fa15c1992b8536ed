"""How firm each verdict is: the share of bootstrap resamples over seeds that give it.

A verdict is computed from per-run values (one run = one eight, or one E8 plane, and one
seed). :func:`bootstrap_verdicts` resamples the seeds with replacement within each eight
(or plane), the same draw for every table of that eight (so paired comparisons stay
paired), recomputes each claim's named numbers on the resampled records and judges them
with the claim's own rule table. Nothing is rerun: the measured records are reused, so a
resample costs only the claim's arithmetic.

The *stability* of a verdict is the share of resamples that give the same verdict. Below
:data:`FRAGILE_BELOW` it is shown as *fragile*, with the verdict most resamples flip to and
what that verdict says (its reading). The tables that only feed readings reported beside a
verdict (:data:`NOT_JUDGED_TABLES`) are left out of the resamples.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._core import CLAIMS, Claim, ClaimSpec, _Values

__all__ = [
    "FRAGILE_BELOW",
    "NOT_JUDGED_TABLES",
    "N_RESAMPLES",
    "Stability",
    "Tally",
    "bootstrap_verdicts",
    "mark_second_seed_set",
    "resample_tables",
    "resample_verdicts",
    "stability_text",
]

#: A verdict given by fewer than this share of the resamples is shown as fragile.
FRAGILE_BELOW = 0.8
#: Resamples of the seeds per study (see the module docstring for their cost).
N_RESAMPLES = 50
#: Tables whose records feed no verdict, only readings reported beside one.
NOT_JUDGED_TABLES = ("E3_one_step", "E3_delay_line", "E5", "E7", "settle_check")
#: First spawn key of the resamples' random streams (clear of the study's own keys).
SEED_KEY = 9000


@dataclass
class Stability:
    """The stability of one verdict.

    Attributes
    ----------
    share : float
        Share of the resamples giving the observed verdict (1.0 when no resample ran).
    n_resamples : int
    counts : dict of str -> int
        Verdict -> resamples giving it.
    fragile : bool
        ``share`` < :data:`FRAGILE_BELOW`.
    flips_to : str
        The verdict most of the other resamples give ("" if none).
    flip_reading : str
        What that verdict says (its reading), from the first resample giving it.
    """

    share: float = 1.0
    n_resamples: int = 0
    counts: dict[str, int] = field(default_factory=dict)
    fragile: bool = False
    flips_to: str = ""
    flip_reading: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {
            "share": self.share,
            "n_resamples": self.n_resamples,
            "counts": dict(self.counts),
            "fragile": self.fragile,
            "flips_to": self.flips_to,
            "flip_reading": self.flip_reading,
        }


def _stratum(r: dict) -> Any:
    return r.get("eight", r.get("geometry"))


def _index(tables: dict) -> dict:
    """table -> stratum -> seed -> its records (records without a seed: key None)."""
    out: dict[str, dict] = {}
    for name, recs in tables.items():
        if name in NOT_JUDGED_TABLES or not isinstance(recs, list):
            continue
        idx: dict[Any, dict[Any, list]] = {}
        for r in recs:
            if not isinstance(r, dict) or "seed" not in r:
                idx.setdefault(None, {}).setdefault(None, []).append(r)
            else:
                idx.setdefault(_stratum(r), {}).setdefault(r["seed"], []).append(r)
        out[name] = idx
    return out


def resample_tables(tables: dict, rng: np.random.Generator, _index_cache=None) -> dict:
    """One bootstrap resample of the seeds of ``tables`` (see the module docstring).

    Within each stratum (eight or plane) the seeds are drawn with replacement, one draw per
    set of seeds (tables with the same seeds of a stratum share it); slot j of the draw keeps
    the records of the drawn seed, relabelled ``seed = j``. Records without a seed are kept.
    """
    index = _index_cache if _index_cache is not None else _index(tables)
    draws: dict[tuple, np.ndarray] = {}
    out: dict[str, list] = {}
    for name in sorted(index):
        recs: list = []
        for stratum in sorted(index[name], key=str):
            by_seed = index[name][stratum]
            if stratum is None:
                recs.extend(by_seed[None])
                continue
            seeds = tuple(sorted(by_seed))
            key = (str(stratum), seeds)
            if key not in draws:
                draws[key] = rng.integers(0, len(seeds), size=len(seeds))
            for j, i in enumerate(draws[key]):
                recs.extend({**r, "seed": j} for r in by_seed[seeds[i]])
        out[name] = recs
    return out


def resample_verdicts(
    result: Any,
    observed: dict[str, str],
    resamples: range,
    specs: list[ClaimSpec] | None = None,
) -> Tally:
    """The verdicts of the resamples ``resamples`` (a part of :func:`bootstrap_verdicts`).

    Resample ``b`` draws from its own stream (spawn key ``(SEED_KEY, b)``), so the parts of
    a bootstrap can run anywhere, in any order: :meth:`Tally.merge` of the parts in the
    order of their ranges is the tally of the whole range.

    Parameters
    ----------
    result : StudyResult
    observed : dict of str -> str
        Claim id -> its verdict on the measured records.
    resamples : range
        The resample indices to judge.
    specs : list of ClaimSpec, optional
        Default: the registered :data:`CLAIMS`.
    """
    specs = specs if specs is not None else list(CLAIMS)
    tally = Tally({s.id: Counter() for s in specs}, {s.id: {} for s in specs})
    index = _index(result.tables)
    base = int(getattr(result.settings, "base_seed", 0))
    for b in resamples:
        rng = np.random.default_rng(np.random.SeedSequence(base, spawn_key=(SEED_KEY, b)))
        tables = resample_tables(result.tables, rng, index)
        for s in specs:
            if observed.get(s.id) in ("not tested", "not testable"):
                tally.counts[s.id][observed[s.id]] += 1
                continue
            values = s.numbers(tables, result.settings)
            verdict, says = s.judge(values)
            tally.counts[s.id][verdict] += 1
            if verdict not in tally.readings[s.id]:
                tally.readings[s.id][verdict] = says.format_map(_Values(values))
    return tally


@dataclass
class Tally:
    """Verdict counts of some resamples, and what each verdict said the first time.

    Attributes
    ----------
    counts : dict of str -> Counter
        Claim id -> verdict -> resamples giving it.
    readings : dict of str -> dict of str -> str
        Claim id -> verdict -> its reading in the first resample giving it.
    """

    counts: dict[str, Counter]
    readings: dict[str, dict[str, str]]

    def merge(self, later: Tally) -> Tally:
        """This tally followed by ``later``'s (resamples after this one's): a new Tally."""
        ids = list(dict.fromkeys([*self.counts, *later.counts]))
        # Counter + Counter keeps this tally's first-seen order, then later's new verdicts
        counts = {k: self.counts.get(k, Counter()) + later.counts.get(k, Counter()) for k in ids}
        readings = {k: {**later.readings.get(k, {}), **self.readings.get(k, {})} for k in ids}
        return Tally(counts, readings)

    def stabilities(self, observed: dict[str, str]) -> dict[str, Stability]:
        """Claim id -> :class:`Stability` of its observed verdict among these resamples."""
        out = {}
        for cid, counts in self.counts.items():
            n = sum(counts.values())
            v = observed.get(cid, "")
            share = counts[v] / n if n else 1.0
            others = [(k, c) for k, c in counts.most_common() if k != v]
            flips = others[0][0] if others else ""
            out[cid] = Stability(
                share=share,
                n_resamples=n,
                counts=dict(counts),
                fragile=share < FRAGILE_BELOW,
                flips_to=flips,
                flip_reading=self.readings[cid].get(flips, ""),
            )
        return out


def bootstrap_verdicts(
    result: Any,
    claims: list[Claim],
    n_resamples: int = N_RESAMPLES,
    specs: list[ClaimSpec] | None = None,
) -> dict[str, Stability]:
    """The stability of every claim's verdict (claim id -> :class:`Stability`).

    Parameters
    ----------
    result : StudyResult
    claims : list of Claim
        The evaluated claims (their verdicts are the ones whose stability is measured).
    n_resamples : int, default=:data:`N_RESAMPLES`
        0 gives every verdict share 1.0 from no resample.
    specs : list of ClaimSpec, optional
        Default: the registered :data:`CLAIMS`.

    See Also
    --------
    resample_verdicts : a part of the resamples (the report runs the parts in its workers,
        :mod:`vqtam.study.report.render`).
    """
    observed = {c.id: c.verdict for c in claims}
    tally = resample_verdicts(result, observed, range(int(n_resamples)), specs)
    return tally.stabilities(observed)


def mark_second_seed_set(claims: list[Claim], base_seed: int, other: list[Claim]) -> None:
    """Record in each claim's ``stability`` whether the second seed set gives its verdict."""
    verdicts = {c.id: c.verdict for c in other}
    for c in claims:
        v = verdicts.get(c.id, "")
        c.stability["second_seed_set"] = {
            "base_seed": int(base_seed),
            "verdict": v,
            "same": v == c.verdict,
        }


def stability_text(st: Stability | dict | None) -> str:
    """``"stable: 97 % of 100 resamples"`` or ``"FRAGILE: 62 % ...; 38 % give partly (...)"``."""
    if st is None:
        return ""
    d = st.as_dict() if isinstance(st, Stability) else st
    n = d.get("n_resamples", 0)
    second = d.get("second_seed_set")
    tail = ""
    if second:
        tail = f"; second seed set (base seed {second['base_seed']}): " + (
            "same verdict" if second["same"] else f"{second['verdict']}"
        )
    if not n:
        return "stability not measured" + tail
    head = f"{d['share']:.0%} of {n} seed resamples"
    if not d["fragile"]:
        return f"stable: {head}{tail}"
    flips = d["flips_to"]
    share = d["counts"].get(flips, 0) / n
    why = f" ({d['flip_reading']})" if d["flip_reading"] else ""
    return f"FRAGILE: {head}; {share:.0%} give {flips}{why}{tail}"
