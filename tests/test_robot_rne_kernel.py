"""The compiled move of the dynamic plant (robot/plants/rne_kernel.py, move_kernel.py) against
the toolbox.

Oracles: the toolbox's own ``rne`` and ``inertia`` (its C code) at random states, and the old
tick-by-tick Python path (:func:`vqtam.robot.plants.rigid_body.toolbox_move`) over whole moves;
the kernel is a line-by-line port, so both must agree bit for bit (the hard bound of the issue
is 1e-10 relative; equality is what the study's unchanged numbers need). Standard DH (PUMA 560,
UR5, the Stanford arm's prismatic joint) and modified DH (Panda). Moves are short (a few dozen
ticks) so the file also runs quickly as plain Python (``NUMBA_DISABLE_JIT=1``).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("roboticstoolbox")

from vqtam.robot.plants.move_kernel import simulate_move
from vqtam.robot.plants.rigid_body import (
    _add_armature,
    _fresh,
    _InverseDynamics,
    perturbed_arm,
    toolbox_move,
)
from vqtam.robot.plants.rne_kernel import arm_table, inertia, rne

pytestmark = pytest.mark.kernels

ARMS = ("Puma560", "UR5", "Panda", "Stanford")  # std, std, modified DH, std with a prismatic
_CACHE: dict = {}


def _arm(name: str):
    """A changed arm: payload off the flange, masses and inertias off, friction, armature."""
    if name not in _CACHE:
        robot = perturbed_arm(name, 2.0, 10.0, -5.0, True, (0.01, 0.02, 0.05), 0.01)
        nominal = _add_armature(_fresh(name), 0.01).nofriction(coulomb=True, viscous=True)
        _CACHE[name] = (robot, nominal, arm_table(robot), arm_table(nominal))
    return _CACHE[name]


def _rel(a, b) -> float:
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


@pytest.mark.parametrize("name", ARMS)
def test_rne_and_inertia_are_the_toolboxs(name):
    robot, _, table, _ = _arm(name)
    rng = np.random.default_rng(7)
    for _ in range(20):
        q, qd, qdd = rng.uniform(-2.0, 2.0, (3, robot.n))
        assert _rel(rne(table, q, qd, qdd), robot.rne(q, qd, qdd)) <= 1e-10
        assert _rel(inertia(table, q), robot.inertia(q)) <= 1e-10
        # the same bits: the same operations in the same order as the C code
        np.testing.assert_array_equal(rne(table, q, qd, qdd), robot.rne(q, qd, qdd))
        np.testing.assert_array_equal(inertia(table, q), robot.inertia(q))


def test_friction_sign_and_gravity_switch():
    robot, _, table, _ = _arm("Puma560")
    q = np.full(6, 0.3)
    for qd in (np.full(6, 0.2), np.full(6, -0.2), np.zeros(6)):  # Coulomb's three branches
        np.testing.assert_array_equal(rne(table, q, qd, 0 * qd), robot.rne(q, qd, 0 * qd))
    no_g = rne(table, q, np.zeros(6), np.zeros(6), gravity=False)
    np.testing.assert_array_equal(no_g, robot.rne(q, np.zeros(6), np.zeros(6), gravity=[0, 0, 0]))
    assert np.abs(rne(table, q, np.zeros(6), np.zeros(6))[1]) > 1.0  # gravity on the shoulder


@settings(max_examples=15, deadline=None)
@given(
    st.sampled_from(ARMS),
    st.lists(st.floats(-3.0, 3.0), min_size=21, max_size=21),
)
def test_rne_matches_at_generated_states(name, values):
    robot, _, table, _ = _arm(name)
    n = robot.n
    q, qd, qdd = (np.array(values[i * 7 : i * 7 + n]) for i in range(3))
    np.testing.assert_array_equal(rne(table, q, qd, qdd), robot.rne(q, qd, qdd))


def _moves(name, controller, limits, n_ticks=40):
    robot, nominal, arm_t, nom_t = _arm(name)
    n = robot.n
    rng = np.random.default_rng(3)
    q0 = rng.uniform(-0.5, 0.5, n)
    qr = q0 + np.linspace(0.0, 0.3, n_ticks)[:, None] * rng.uniform(-1, 1, n)
    qdr = np.gradient(qr, 1e-3, axis=0)
    qddr = np.gradient(qdr, 1e-3, axis=0)
    kp, kd = np.full(n, 900.0), np.full(n, 60.0)
    if controller == "pd_gravity":  # N m/rad: scaled by the inertia, as the plant does
        m_diag = np.diag(inertia(nom_t, q0))
        kp, kd = kp * m_diag, kd * m_diag
    out = []
    for move, nom, arm in (
        (simulate_move, nom_t, arm_t),
        (toolbox_move, _InverseDynamics(nominal), _InverseDynamics(robot)),
    ):
        q, qd = q0.copy(), np.zeros(n)
        peaks = (np.zeros(n), np.zeros(n))
        sat, rec = move(nom, arm, kp, kd, 1e-3, controller == "computed_torque", limits, q, qd,
                        (qr, qdr, qddr), *peaks, True)  # fmt: skip
        out.append((q, qd, *peaks, sat, rec))
    return out


@pytest.mark.parametrize("name", ["Puma560", "Panda"])
@pytest.mark.parametrize("controller", ["computed_torque", "pd_gravity"])
def test_a_move_is_the_toolbox_paths_bit_for_bit(name, controller):
    kernel, toolbox = _moves(name, controller, None)
    for a, b in zip(kernel, toolbox, strict=True):
        np.testing.assert_array_equal(a, b)
    assert np.all(np.isfinite(kernel[0]))
    assert np.abs(kernel[0] - toolbox[5][0]).max() > 0.01  # the arm moved


def test_clipped_ticks_are_counted_as_the_toolbox_path_counts_them():
    kernel, toolbox = _moves("Puma560", "computed_torque", np.full(6, 5.0))
    assert kernel[4] == toolbox[4] > 0  # the saturation count
    for a, b in zip(kernel, toolbox, strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_singular_inertia_is_refused_naming_the_tick():
    robot = perturbed_arm("UR5", armature=0.0)  # no rotor inertia: M(q) singular (module doc)
    table = arm_table(robot)
    n = robot.n
    M = inertia(table, np.zeros(n))
    if np.linalg.matrix_rank(M) == n:
        pytest.skip("this toolbox's UR5 has a regular M(q) without armature")
    q = np.zeros(n)
    ref = (np.zeros((3, n)), np.zeros((3, n)), np.zeros((3, n)))
    with pytest.raises(np.linalg.LinAlgError, match="singular at tick 0"):
        simulate_move(table, table, np.ones(n), np.ones(n), 1e-3, True, None, q, np.zeros(n),
                      ref, np.zeros(n), np.zeros(n), False)  # fmt: skip


def test_one_compiled_signature_whatever_the_inputs_flags():
    """Limits or none, read-only or writable references: one compilation (the study's
    precompile and ``vqtam warmup`` compile it once for every arm)."""
    from numba.core import config

    from vqtam.robot.plants import move_kernel

    _, _, table, _ = _arm("Puma560")
    ref = np.zeros((2, 6))
    ref.setflags(write=False)
    for limits in (None, np.full(6, 50.0)):
        simulate_move(table, table, np.ones(6), np.ones(6), 1e-3, True, limits, np.zeros(6),
                      np.zeros(6), (ref, ref, ref), np.zeros(6), np.zeros(6), False)  # fmt: skip
    if not config.DISABLE_JIT:
        assert len(move_kernel._move.signatures) == 1


def test_plants_share_built_models_but_hand_out_their_own_copies():
    from vqtam.robot import DynamicPuma

    a, b = DynamicPuma(payload_kg=1.5), DynamicPuma(payload_kg=1.5)
    assert a._arm_model is b._arm_model  # built once for the setting
    assert DynamicPuma(payload_kg=1.0)._arm_model is not a._arm_model
    mass = b.arm.links[2].m
    a.arm.links[2].m = 99.0  # a's own copy: b and the shared model keep theirs
    assert b.arm.links[2].m == mass == a._arm_model.links[2].m
    assert a.arm.name == "perturbed Puma560" and a.nominal.name == "nominal Puma560"
    q0 = a.read().q
    a.command(q0 + 0.05)
    b.command(q0 + 0.05)
    np.testing.assert_array_equal(a.read().q, b.read().q)
