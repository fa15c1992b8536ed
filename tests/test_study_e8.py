"""vqtam.study.experiments.e8_stretch: memory against the length of the repeated stretch."""

import numpy as np
import pytest

from vqtam.study import e8_stretch as e8
from vqtam.study.claims.stretch import verdict
from vqtam.study.report.figures_beyond import e8_figure


def _settings(**kw):
    return e8.E8Settings(**{"stretches": (1, 2), "n_seeds": 1, "extra_memories": 1, **kw})


# ---------------------------------------------------------------------------- trajectories
@pytest.mark.parametrize("geometry", sorted(e8.GEOMETRIES))
@pytest.mark.parametrize("stretch", [1, 2, 3, 4])
def test_trajectories_pass_their_stretch_twice(geometry, stretch):
    from vqtam.robot.plants.kinematics import ee_positions

    t = e8.stretch_trajectory(stretch, geometry)
    m = 3
    assert t.period == 2 * (stretch + m)
    assert t.joints.shape == (t.period + 1, 6)
    np.testing.assert_array_equal(t.joints[-1], t.joints[0])
    np.testing.assert_array_equal(t.joints[stretch + m : 2 * stretch + m], t.joints[:stretch])
    np.testing.assert_allclose(ee_positions(t.joints), t.points, atol=1e-9)
    # the states outside the stretch are all distinct, and far apart from one another
    distinct = np.unique(np.round(t.cycle, 12), axis=0)
    assert len(distinct) == stretch + 2 * m
    assert np.rad2deg(t.tolerance()) > 2.0
    assert t.predicted_memory == stretch + 1
    # the two lobes leave the stretch to opposite sides
    lobe_a = t.points[stretch : stretch + m].mean(axis=0)
    lobe_b = t.points[2 * stretch + m : 2 * stretch + 2 * m].mean(axis=0)
    assert np.linalg.norm(lobe_a - lobe_b) > 0.2


def test_bad_trajectory_arguments():
    with pytest.raises(ValueError, match="geometry must be one of"):
        e8.stretch_trajectory(1, "diagonal")
    with pytest.raises(ValueError, match="stretch must be an integer >= 1"):
        e8.stretch_trajectory(0)
    with pytest.raises(ValueError, match="geometries must be among"):
        e8.E8Settings(geometries=("diagonal",)).check()


# ---------------------------------------------------------------------------- the criterion
def _taught(stretch=2):
    return np.asarray(e8.stretch_trajectory(stretch, "vertical").joints)


def test_exact_setpoints_are_in_order_and_reproduced():
    taught = _taught()
    period = len(taught) - 1
    sp = taught[(np.arange(2 * period) + 1) % period]
    assert e8.reproduces(sp, taught, 1e-3)[:2] == (True, True)


def test_taking_the_same_lobe_twice_is_out_of_order():
    # At the end of the stretch (state L - 1 = 1), the second pass goes to lobe A again.
    L, m = 2, 3
    taught = _taught(L)
    period = len(taught) - 1
    want = (np.arange(2 * period) + 1) % period
    wrong = want.copy()
    wrong[2 * L + m - 1] = L  # should be lobe B's first state, 2L + m
    in_order, ok, err = e8.reproduces(taught[wrong], taught, 1e-3)
    assert not in_order and not ok and err > 0.1


def test_tolerance_boundary():
    taught = _taught()
    period = len(taught) - 1
    sp = taught[(np.arange(period) + 1) % period].copy()
    tol = float(np.deg2rad(3.0))
    step = np.zeros(6)
    step[0] = 1.0
    inside = sp.copy()
    inside[3] += 0.99 * tol * step
    outside = sp.copy()
    outside[3] += 1.01 * tol * step
    assert e8.reproduces(inside, taught, tol)[:2] == (True, True)
    assert e8.reproduces(outside, taught, tol)[:2] == (True, False)
    assert e8.reproduces(sp[:0], taught, tol)[:2] == (False, False)


# ---------------------------------------------------------------------------- smallest memory
def _records(runs, stretch=2, method="VQTAM", criterion="in_order"):
    return [
        {
            "method": method,
            "geometry": "vertical",
            "seed": 0,
            "stretch": stretch,
            "memory": m,
            "in_order": ok,
            "reproduced": ok,
        }
        for m, ok in runs.items()
    ]


@pytest.mark.parametrize(
    ("runs", "expected"),
    [
        ({1: False, 2: False, 3: True, 4: True}, 3),
        ({1: False, 2: True, 3: False, 4: True}, 4),  # every longer memory must work too
        ({1: False, 2: False, 3: True, 4: False}, None),
        ({1: True, 2: True, 3: True}, 1),
    ],
)
def test_smallest_memory(runs, expected):
    (row,) = e8.smallest_memories(_records(runs))
    assert row["smallest_memory"] == expected
    assert row["as_predicted"] == (expected == 3)


def test_smallest_memory_criterion_is_checked():
    with pytest.raises(ValueError, match="criterion must be"):
        e8.smallest_memories([], "accurate")


# ---------------------------------------------------------------------------- the verdict
def _numbers(n_cases, n_hit):
    return {"n_cases": n_cases, "n_as_predicted": n_hit, "share_as_predicted": n_hit / n_cases}


@pytest.mark.parametrize(
    ("n_cases", "n_hit", "expected"),
    [
        (10, 10, "reproduced"),
        (10, 9, "partly"),
        (10, 8, "partly"),  # exactly the partly share
        (10, 7, "not reproduced"),
        (100, 79, "not reproduced"),
    ],
)
def test_verdict_boundaries(n_cases, n_hit, expected):
    assert verdict(_numbers(n_cases, n_hit)) == expected


def test_verdict_without_cases():
    assert verdict({"n_cases": 0, "n_as_predicted": 0, "share_as_predicted": 0.0}) == (
        "not reproduced"
    )
    from vqtam.study.claims import spec
    from vqtam.study.claims._core import evaluate

    assert evaluate(spec("C8"), {"E8": []}, None).verdict == "not tested"


def test_the_claim_reads_the_records():
    from vqtam.study.claims import spec
    from vqtam.study.claims._core import evaluate

    ok = _records({1: False, 2: False, 3: True}) + _records(
        {1: False, 2: False, 3: True}, method="LookupTable"
    )
    c = evaluate(spec("C8"), {"E8": ok}, None)
    assert c.verdict == "reproduced"
    assert "L + 1 in 1 of 1 cases" in c.measured and "L=2: 3" in c.measured
    bad = [dict(r, in_order=r["memory"] >= 1) for r in ok]  # memory 1 already suffices
    c = evaluate(spec("C8"), {"E8": bad}, None)
    assert c.verdict == "not reproduced" and c.numbers["n_shorter"] == 1


def test_summary_counts_shorter_and_longer():
    recs = (
        _records({1: False, 2: False, 3: True}, stretch=2)  # as predicted
        + [dict(r, seed=1) for r in _records({1: False, 2: True, 3: True}, stretch=2)]
        + [dict(r, seed=2) for r in _records({1: False, 2: False, 3: False}, stretch=2)]
    )
    n = e8.summarize_e8(recs)
    assert (n["n_cases"], n["n_as_predicted"], n["n_shorter"], n["n_longer"]) == (3, 1, 1, 1)
    assert n["median_smallest"] == [None]
    assert verdict(n) == "not reproduced"


# ---------------------------------------------------------------------------- behaviour
@pytest.mark.parametrize("geometry", sorted(e8.GEOMETRIES))
@pytest.mark.parametrize("seed", [0, 1])
def test_the_smallest_memory_is_the_stretch_plus_one(geometry, seed):
    from vqtam.study.settings import PAPER_MODEL

    recs = e8.run_case(_settings(), geometry, seed, tuple(PAPER_MODEL.items()))
    assert {r["stretch"] for r in recs} == {1, 2}
    for method in e8.E8_METHODS:
        n = e8.summarize_e8(recs, method)
        assert n["n_cases"] == 2
        assert n["median_smallest"] == [2.0, 3.0], (method, n)
        assert verdict(n) == "reproduced"


def test_run_is_the_same_serially_and_in_tasks():
    from vqtam.study.settings import PAPER_MODEL

    s = _settings(stretches=(1,), geometries=("horizontal",))
    recs = e8.run_e8(s)
    (task,) = e8.tasks(s, tuple(PAPER_MODEL.items()))
    assert task() == recs
    assert len(recs) == 2 * 2 + 2  # taught once: two methods; each pass: VQTAM; memories 1-2


def test_figure(tmp_path):
    recs = _records({1: False, 2: False, 3: True}) + _records(
        {1: False, 2: False, 3: True}, method="LookupTable"
    )
    fig = e8_figure(recs)
    assert len(fig.axes) == 2
    fig.savefig(tmp_path / "e8.png")
    assert (tmp_path / "e8.png").stat().st_size > 1000


def _rec(protocol, L, memory, ok, method="VQTAM"):
    return {
        "geometry": "vertical",
        "seed": 0,
        "stretch": L,
        "protocol": protocol,
        "method": method,
        "memory": memory,
        "predicted_memory": L + 1,
        "in_order": ok,
        "reproduced": ok,
        "max_error_deg": 0.0,
    }


def test_c8_is_judged_with_the_stretch_recorded_at_each_pass():
    from vqtam.study.claims import spec

    # taught once: memory 1 fails by construction; each pass: memory 1 already works
    recs = [_rec("once", 1, m, m >= 2) for m in (1, 2, 3)]
    recs += [_rec("once", 1, m, m >= 2, "LookupTable") for m in (1, 2, 3)]
    recs += [_rec("each pass", 1, m, True) for m in (1, 2, 3)]
    c8 = spec("C8")
    n = c8.numbers({"E8": recs}, None)
    assert n["judged_protocol"] == "each pass" and n["n_shorter"] == 1
    assert n["once_n_as_predicted"] == 1
    assert c8.judge(n)[0] == "not reproduced"
    # the text per L is the report table's column, for the judged protocol
    assert "L=1: 1: 1" in n["_medians"] and "L=1: 2: 1" in n["_once"]
    # without the each-pass runs, the taught-once runs are judged
    n = c8.numbers({"E8": [r for r in recs if r["protocol"] == "once"]}, None)
    assert n["judged_protocol"] == "once" and c8.judge(n)[0] == "reproduced"
    rows = e8.table_rows(recs)
    assert {r["stretch taught"] for r in rows} == {"once", "each pass"}
