"""The supervisor's one-call collision kernel gives the answers of the per-array kernel.

:func:`~vqtam.robot.safety.tick_kernel.sweep_tick` (packed arrays, bounding balls before exact
distances, the last answer kept) against
:func:`~vqtam.robot.safety.capsule_kernels.sweep_packed` (issue 16's first compiled sweep):
the same (n, i, what, index, capsule, distance), bit for bit, on generated motions, obstacles
near the arm and three arms; and the kept answer is never returned for another motion.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vqtam.robot.plants.arms import joint_limits, resolve_arm
from vqtam.robot.plants.obstacles import Box, Floor, Sphere
from vqtam.robot.safety.arm_collision import ArmCollision
from vqtam.robot.safety.capsule_kernels import sweep_packed
from vqtam.robot.safety.collision import _MAX_SWEEP
from vqtam.robot.safety.tick_kernel import new_state, sweep_tick

pytestmark = pytest.mark.kernels

ARMS = ("Puma560", "Panda", "UR5")
_ROBOTS = {}


def robot_of(name):
    if name not in _ROBOTS:
        _ROBOTS[name] = resolve_arm(name)
    return _ROBOTS[name]


def old_answer(model, q_a, q_b, spacing, swept):
    """The first compiled sweep's answer: sweep_packed on the model's unpacked arrays."""
    a, d, ca, sa, offset, mdh, base = model._dh
    g = model.geometry
    obs = np.ascontiguousarray(np.column_stack([model.kinds, model.pars]).reshape(-1, 7))
    return sweep_packed(
        q_a, q_b, spacing, model.reach, _MAX_SWEEP, np.ascontiguousarray([a, d, ca, sa, offset]),
        mdh, base, model._caps, g.frame, obs, model.mask, model.pairs, model.clearance, swept,
    )  # fmt: skip


def new_answer(model, q_a, q_b, spacing, swept, state=None):
    state = new_state(len(q_b), model.geometry.n_capsules) if state is None else state
    i = sweep_tick(q_a, q_b, spacing, swept, model._fdat, model._idat, state)
    h = 2 * len(q_b) + 3
    n, i2, what, idx, cap, dist = state[h : h + 6]
    assert i == i2
    return int(n), int(i), int(what), int(idx), int(cap), float(dist)


def obstacles_near(draw, model, q):
    """One to three obstacles within ~0.4 m of random capsules of the arm at q."""
    w0, w1 = model.geometry.world(model.frames(q))
    out = []
    for _ in range(draw(st.integers(1, 3))):
        c = draw(st.integers(0, model.geometry.n_capsules - 1))
        s = draw(st.floats(0.0, 1.0))
        off = np.array(draw(st.lists(st.floats(-0.4, 0.4), min_size=3, max_size=3)))
        p = w0[c] + s * (w1[c] - w0[c]) + off
        kind = draw(st.sampled_from(["sphere", "box", "floor"]))
        if kind == "sphere":
            out.append(Sphere(tuple(p), draw(st.floats(0.005, 0.15))))
        elif kind == "box":
            size = np.array(draw(st.lists(st.floats(0.01, 0.4), min_size=3, max_size=3)))
            out.append(Box(tuple(p - size / 2), tuple(p + size / 2)))
        else:
            out.append(Floor(float(p[2])))
    return out


@pytest.mark.parametrize("name", ARMS)
@given(data=st.data())
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_the_tick_kernel_answers_as_the_per_array_kernel(name, data):
    robot = robot_of(name)
    lo, hi = joint_limits(robot)
    u = np.array(data.draw(st.lists(st.floats(0, 1), min_size=robot.n, max_size=robot.n)))
    q_a = lo + (hi - lo) * u
    step = data.draw(st.sampled_from([0.002, 0.02, 0.3]))  # a 1 kHz tick .. a sparse state
    dq = np.array(data.draw(st.lists(st.floats(-1, 1), min_size=robot.n, max_size=robot.n)))
    q_b = q_a + step * dq
    probe = ArmCollision(robot, [], 0.05, self_collision=False)
    obstacles = obstacles_near(data.draw, probe, q_b)
    clearance = data.draw(st.sampled_from([0.0, 0.01, 0.05]))
    model = ArmCollision(robot, obstacles, clearance, data.draw(st.booleans()))
    assert model.compiled
    spacing = max(clearance, 1e-3)
    for swept in (True, False):
        assert new_answer(model, q_a, q_b, spacing, swept) == old_answer(
            model, q_a, q_b, spacing, swept
        )


def test_the_kept_answer_is_only_returned_for_the_same_motion():
    """Alternating a colliding and a clear motion on one state: each gets its own answer (a
    kept answer returned for a different q_a, q_b, spacing or mode would fail here)."""
    robot = robot_of("Puma560")
    q = np.zeros(6)
    probe = ArmCollision(robot, [], 0.05, self_collision=False)
    w0, w1 = probe.geometry.world(probe.frames(q))
    tip = w1[int(np.argmax(probe.geometry.link))]
    model = ArmCollision(robot, [Sphere(tuple(tip), 0.01)], 0.05)
    far = q + np.array([1.0, 0, 0, 0, 0, 0])
    state = new_state(6, model.geometry.n_capsules)
    cases = [
        (far, q, 0.05, True),  # ends in the ball
        (far, far + 0.01, 0.05, True),  # clear
        (far, q, 0.05, False),  # the point check of q: in the ball
        (q, far, 0.05, False),  # the point check of far: clear
        (q + 1e-12, far, 0.05, True),  # starts in the ball, q_a changed by 1e-12
        (far, q, 0.02, True),  # the spacing changed
    ]
    for _ in range(2):
        for q_a, q_b, spacing, swept in cases:
            mine = new_answer(model, q_a, q_b, spacing, swept, state)
            assert mine == old_answer(model, q_a, q_b, spacing, swept)
            assert mine == new_answer(model, q_a, q_b, spacing, swept, state)  # kept, same
    assert [new_answer(model, *c)[1] > 0 for c in cases] == [True, False, True, False, True, True]


def test_the_supervisor_model_stops_where_the_point_distances_say():
    """The model's sweep (the tick kernel) at a configuration agrees with its exact distances
    (``ArmCollision.distances``, the never-optimistic property's function)."""
    robot = robot_of("Puma560")
    rng = np.random.default_rng(16)
    lo, hi = joint_limits(robot)
    obstacles = [
        Floor(0.05),
        Sphere((0.9, 0.6, 0.2), 0.05),
        Box((-0.6, 0.4, 0.0), (-0.2, 0.8, 0.6)),
    ]
    model = ArmCollision(robot, obstacles, 0.05, self_collision=False)
    hits = 0
    for _ in range(300):
        q = lo + (hi - lo) * rng.uniform(size=6)
        d = np.where(model.mask, model.distances(q), np.inf)
        hit = model.sweep(None, q, None)
        assert (hit is not None) == bool((d < 0.05).any())
        hits += hit is not None
    assert 0 < hits < 300


def test_a_configuration_of_the_wrong_length_is_refused_before_the_kernel_reads_it():
    model = ArmCollision(robot_of("Puma560"), [Floor(0.0)], 0.05)
    with pytest.raises(
        ValueError, match=r"q_a, q_b must have shape \(6,\), got \(6,\) and \(5,\)"
    ):
        model.sweep(np.zeros(6), np.zeros(5), 0.05)
    with pytest.raises(ValueError, match="got \\(7,\\)"):
        model.sweep(np.zeros(7), np.zeros(6), 0.05)
