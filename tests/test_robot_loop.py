"""The closed loop of Fig. 2 on the four eights, and what a run records.

NRMSE here is eq. 14 (:func:`vqtam.nrmse`, RMS over the 6 joints and the reproduced states) of
the reproduced states against the desired ones: the run starts at the crossing (state 0) from
the model's start history, step k should reach state k + 1 of the eight, going round; the
"setpoints" NRMSE uses the model's outputs theta_hat(k + 1) (eq. 13, what the paper's figures
show), the "measured" one the joints the plant reached and fed back.
"""

import functools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import vqtam
from vqtam.robot import (
    DynamicPuma,
    KinematicPuma,
    Plant,
    Supervisor,
    ee_positions,
    figure_eights,
    read_log,
    reproduce,
    teach,
)
from vqtam.robot.files import journal_path

EIGHTS = figure_eights()
DEG = np.pi / 180


def nrmse_deg(desired, reproduced):
    return float(np.rad2deg(vqtam.nrmse(desired, reproduced)))


@functools.cache
def taught_model(eight, memory, seed=0):
    """Walk-through teaching on the 0.5 deg kinematic PUMA, then the paper's settings.

    Cached: the tests only read the models (it saves fits when CI reruns without numba).
    """
    taught = teach(KinematicPuma(0.5, random_state=seed), eight.joints)
    return vqtam.TrajectoryModel(memory=memory, random_state=seed).fit(taught, cyclic=True)


# ---------------------------------------------------------------------------- Fig. 3
@pytest.mark.kernels
@pytest.mark.parametrize("eight", EIGHTS, ids=[e.name for e in EIGHTS])
def test_memory_two_reproduces_each_eight_within_one_degree(eight):
    model = taught_model(eight, memory=2)
    plant = KinematicPuma(0.5, random_state=10)
    log = reproduce(model, plant, model.start_histories_[0], 16, Supervisor())
    assert log.completed, log.stop_message
    desired = eight.desired(16)
    assert nrmse_deg(desired, log.setpoints) < 1.0
    assert nrmse_deg(desired, log.measured) < 1.0
    # one lap (the paper's N_s = 9 states, 8 after the given start) on its own too
    assert nrmse_deg(desired[:8], log.measured[:8]) < 1.0
    # every distinct state, in the eight's order
    assert eight.reproduced(log.trajectory(include_start=True)) == eight.distinct_states


@pytest.mark.kernels
@pytest.mark.parametrize("eight", EIGHTS, ids=[e.name for e in EIGHTS])
def test_memory_one_does_not_get_past_the_crossing(eight):
    # Fig. 3b: with memory 1 the crossing's two successors share one input, so the model
    # answers their blend; it never reaches states 1 or 5, reproduces at most half of the 7
    # distinct states in order (at most the crossing and one state per lobe: 3 and 7)
    model = taught_model(eight, memory=1)
    plant = KinematicPuma(0.5, random_state=10)
    log = reproduce(
        model,
        plant,
        model.start_histories_[0],
        16,
        Supervisor(novelty_threshold=None, max_joint_step=None),
    )
    path = log.trajectory(include_start=True)
    reproduced = eight.reproduced(path)
    assert len(reproduced) <= 3
    assert set(reproduced) <= {0, 3, 7}
    assert not {1, 5} & set(eight.visited(path))
    assert nrmse_deg(eight.desired(log.n_steps), log.measured) > 5.0


@pytest.mark.kernels
@pytest.mark.parametrize("eight", EIGHTS, ids=[e.name for e in EIGHTS])
def test_dynamic_puma_with_two_kg_payload_still_follows_the_eight(eight):
    # taught on the nominal arm, reproduced with 2 kg at the tool the controller does not
    # know about. Bound checked: NRMSE of the measured states < 1 deg (measured here: about
    # 0.1 deg; the payload's steady-state error is about 0.3 deg on the worst joint)
    taught = teach(DynamicPuma(q0=eight.joints[0]), eight.joints)
    model = vqtam.TrajectoryModel(memory=2, random_state=0).fit(taught, cyclic=True)
    plant = DynamicPuma(payload_kg=2.0, q0=eight.joints[0])
    log = reproduce(model, plant, model.start_histories_[0], 8, Supervisor())
    assert log.completed, log.stop_message
    assert nrmse_deg(eight.desired(8), log.measured) < 1.0
    assert eight.reproduced(log.trajectory(include_start=True)) == eight.distinct_states
    assert np.abs(log.measured - log.setpoints).max() > 0.05 * DEG  # the payload does show


# ---------------------------------------------------------------------------- the log
@pytest.mark.kernels
def test_log_contents():
    eight = EIGHTS[0]
    model = taught_model(eight, 2)
    log = reproduce(model, KinematicPuma(0.5, random_state=1), model.start_histories_[0], 5)
    assert log.n_steps == 5 and log.stop_step == 5 and log.completed
    assert log.setpoints.shape == log.measured.shape == (5, 6)
    assert np.allclose(log.ee_positions, ee_positions(log.measured), atol=1e-12)
    assert np.array_equal(log.timestamps, np.arange(2.0, 7.0))  # 1 s per command, after start
    assert np.all(log.step_time > 0) and np.all(log.model_time > 0)
    assert np.all(log.step_time >= log.model_time + log.supervisor_time + log.plant_time)
    assert np.all(np.isnan(log.held_setpoint))  # completed: nothing held
    assert log.initial_history.shape == (2, 6)
    assert log.trajectory(include_start=True).shape == (6, 6)


class LookupModel:
    """A model with only ``memory`` and ``predict_next``: the nearest stored window."""

    def __init__(self, states, memory=2):
        self.memory = memory
        n = len(states)
        self.windows = np.array([states[(np.arange(k - memory + 1, k + 1)) % n] for k in range(n)])
        self.successors = states[(np.arange(n) + 1) % n]

    def predict_next(self, history):
        d = np.linalg.norm((self.windows - history[None]).reshape(len(self.windows), -1), axis=1)
        return self.successors[int(np.argmin(d))]


def test_any_model_with_predict_next_plugs_in():
    eight = EIGHTS[1]
    model = LookupModel(eight.cycle)
    start = eight.cycle[[-1, 0]]
    log = reproduce(model, KinematicPuma(0.5, random_state=2), start, 16, Supervisor())
    assert log.completed
    assert nrmse_deg(eight.desired(16), log.setpoints) < 1e-9


@pytest.mark.kernels
def test_fast_path_and_predict_next_give_the_same_run():
    eight = EIGHTS[2]
    model = taught_model(eight, 2)

    class Slow:  # the same model seen only through predict_next
        memory, n_dims_ = model.memory, model.n_dims_
        predict_next = staticmethod(model.predict_next)

    a = reproduce(model, KinematicPuma(0.5, random_state=4), model.start_histories_[0], 12)
    b = reproduce(Slow(), KinematicPuma(0.5, random_state=4), model.start_histories_[0], 12)
    assert np.array_equal(a.setpoints, b.setpoints)
    assert np.array_equal(a.measured, b.measured)


@pytest.mark.kernels
@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_log_written_to_disk_is_the_log(tmp_path, suffix):
    model = taught_model(EIGHTS[0], 2)
    path = tmp_path / f"run{suffix}"
    log = reproduce(
        model,
        KinematicPuma(random_state=0),
        model.start_histories_[0],
        6,
        Supervisor(),
        log_path=path,
        meta={"eight": "vertical_gerono"},
    )
    disk = read_log(path)
    for name in (
        "setpoints",
        "measured",
        "timestamps",
        "step_time",
        "ee_positions",
        "initial_history",
    ):
        assert np.array_equal(getattr(disk, name), getattr(log, name))
    assert disk.stop_reason == "completed" and disk.meta["eight"] == "vertical_gerono"
    assert not journal_path(path).exists()


# ---------------------------------------------------------------------------- faults
class Failing(KinematicPuma):
    def __init__(self, at, error, **kwargs):
        super().__init__(**kwargs)
        self.at, self.error, self.n = at, error, 0

    def command(self, setpoint):
        if self.n == self.at:
            raise self.error
        self.n += 1
        super().command(setpoint)


@pytest.mark.kernels
def test_a_plant_error_is_a_stop_not_an_exception(tmp_path):
    model = taught_model(EIGHTS[0], 2)
    path = tmp_path / "run.csv"
    plant = Failing(at=4, error=RuntimeError("servo amplifier fault"))
    log = reproduce(model, plant, model.start_histories_[0], 8, Supervisor(), log_path=path)
    assert log.stop_reason == "plant_error" and log.n_steps == 3
    assert "servo amplifier fault" in log.stop_message
    assert read_log(path).n_steps == 3


def test_a_model_error_is_a_stop_not_an_exception():
    class Bad:
        memory = 2

        def __init__(self):
            self.calls = 0

        def predict_next(self, history):
            self.calls += 1
            if self.calls == 3:
                raise ArithmeticError("broken model")
            return history[-1]

    start = EIGHTS[0].cycle[[-1, 0]]
    log = reproduce(Bad(), KinematicPuma(0.0), start, 8)
    assert log.stop_reason == "model_error" and log.n_steps == 2
    assert "broken model" in log.stop_message


@pytest.mark.kernels
def test_keyboard_interrupt_writes_the_log_then_propagates(tmp_path):
    model = taught_model(EIGHTS[0], 2)
    path = tmp_path / "run.npz"
    with pytest.raises(KeyboardInterrupt):
        reproduce(
            model,
            Failing(at=5, error=KeyboardInterrupt()),
            model.start_histories_[0],
            8,
            log_path=path,
        )
    log = read_log(path)
    assert log.stop_reason == "interrupted" and log.n_steps == 4


@pytest.mark.kernels
def test_a_crash_leaves_a_journal_with_every_completed_step(tmp_path):
    model = taught_model(EIGHTS[0], 2)
    path = tmp_path / "run.csv"
    with pytest.raises(SystemExit):  # not caught by the loop: stands for a hard crash
        reproduce(
            model, Failing(at=4, error=SystemExit(3)), model.start_histories_[0], 8, log_path=path
        )
    assert not path.exists()
    journal = read_log(journal_path(path))
    assert journal.stop_reason == "incomplete" and journal.n_steps == 3
    assert np.all(np.isfinite(journal.measured))


# ---------------------------------------------------------------------------- bad input
@pytest.mark.kernels
def test_bad_input_is_rejected_before_anything_moves(tmp_path):
    model = taught_model(EIGHTS[0], 2)
    plant = KinematicPuma()
    with pytest.raises(
        ValueError,
        match=r"initial_history must have shape \(memory, n_joints\) "
        r"= \(2, 6\).*got an array of shape \(3, 6\)",
    ):
        reproduce(model, plant, np.zeros((3, 6)), 5)
    with pytest.raises(ValueError, match=r"initial_history must have shape.*\(2, 5\)"):
        reproduce(model, plant, np.zeros((2, 5)), 5)
    with pytest.raises(ValueError, match="initial_history must contain only finite values"):
        reproduce(model, plant, np.full((2, 6), np.nan), 5)
    with pytest.raises(ValueError, match="n_steps must be an integer >= 0"):
        reproduce(model, plant, model.start_histories_[0], -1)
    with pytest.raises(TypeError, match="model must have `memory` and `predict_next"):
        reproduce(object(), plant, model.start_histories_[0], 5)
    with pytest.raises(TypeError, match=r"plant must be a vqtam\.robot\.Plant"):
        reproduce(model, "puma", model.start_histories_[0], 5)
    with pytest.raises(TypeError, match=r"supervisor must be a vqtam\.robot\.Supervisor"):
        reproduce(model, plant, model.start_histories_[0], 5, supervisor="strict")
    (tmp_path / "d.csv").mkdir()
    with pytest.raises(OSError, match="is a directory"):
        reproduce(model, plant, model.start_histories_[0], 5, log_path=tmp_path / "d.csv")
    with pytest.raises(ValueError, match=r"log_path must end in \.csv or \.npz"):
        reproduce(model, plant, model.start_histories_[0], 5, log_path=tmp_path / "run.txt")
    with pytest.raises(TypeError, match="meta must hold JSON-compatible values only"):
        reproduce(model, plant, model.start_histories_[0], 5, meta={"plant": plant})
    assert plant.n_commands == 0

    class TwoJoints(Plant):
        n_joints, qlim = 2, np.array([[-1.0, -1.0], [1.0, 1.0]])

        def command(self, setpoint):
            pass

        def read(self, timeout=None):
            return None

    with pytest.raises(ValueError, match="the model predicts 6 dimensions but the plant has 2"):
        reproduce(model, TwoJoints(), np.zeros((2, 2)), 5)


# ---------------------------------------------------------------------------- properties
@settings(max_examples=15, deadline=None)
@given(n_steps=st.integers(0, 12), seed=st.integers(0, 1000), memory=st.integers(1, 3))
def test_log_shapes_are_consistent(n_steps, seed, memory):
    eight = EIGHTS[3]
    model = LookupModel(eight.cycle, memory=memory)
    start = eight.cycle[(np.arange(-memory + 1, 1)) % 8]
    log = reproduce(model, KinematicPuma(0.5, random_state=seed), start, n_steps)
    assert log.completed and log.n_steps == n_steps == log.stop_step
    for name in ("setpoints", "measured"):
        assert getattr(log, name).shape == (n_steps, 6)
    for name in ("timestamps", "step_time", "model_time", "supervisor_time", "plant_time"):
        assert getattr(log, name).shape == (n_steps,)
    assert log.ee_positions.shape == (n_steps, 3)
    assert log.initial_history.shape == (memory, 6)


@pytest.mark.kernels
def test_models_without_a_compiled_fast_path_run_through_predict_next():
    # a model whose fast_path() raises is driven through predict_next
    eight = EIGHTS[0]
    model = taught_model(eight, 2)

    class NoFastPath:
        memory, n_dims_, estimator_ = model.memory, model.n_dims_, model.estimator_
        predict_next = staticmethod(model.predict_next)
        novelty = staticmethod(model.novelty)

        def fast_path(self):
            raise ValueError("no fast path for this model")

    log = reproduce(
        NoFastPath(),
        KinematicPuma(0.5, random_state=3),
        model.start_histories_[0],
        8,
        Supervisor(),
    )
    assert log.completed
    assert nrmse_deg(eight.desired(8), log.measured) < 1.0


@pytest.mark.parametrize("name", ["LookupTable", "CTH"])
def test_the_baselines_plug_into_the_loop(name):
    import vqtam.baselines

    eight = EIGHTS[2]
    taught = teach(KinematicPuma(0.5, random_state=0), eight.joints)
    model = getattr(vqtam.baselines, name)(memory=2).fit(taught, cyclic=True)
    log = reproduce(
        model, KinematicPuma(0.5, random_state=5), model.start_histories_[0], 16, Supervisor()
    )
    assert log.completed, log.stop_message
    assert nrmse_deg(eight.desired(16), log.measured) < 1.0


@pytest.mark.parametrize("output", ["llm", "ksom"])
def test_local_linear_and_context_models_run_through_their_fast_path(output):
    from vqtam.robot.loop.closed import _FastStepper, _stepper

    eight = EIGHTS[0]
    taught = teach(KinematicPuma(0.5, random_state=0), eight.joints)
    model = vqtam.TrajectoryModel(memory=2, output=output, random_state=0).fit(taught, cyclic=True)
    assert isinstance(_stepper(model, model.start_histories_[0], True), _FastStepper)
    log = reproduce(model, KinematicPuma(0.5, random_state=1), model.start_histories_[0], 8)
    assert log.completed
    assert nrmse_deg(eight.desired(8), log.measured) < 1.0
    ctx = vqtam.TrajectoryModel(memory=2, context="label", random_state=0)
    ctx.fit([taught], cyclic=True)
    bound = ctx.select(0)
    assert isinstance(_stepper(bound, bound.start_histories_[0], True), _FastStepper)
    log = reproduce(bound, KinematicPuma(0.5, random_state=1), bound.start_histories_[0], 8)
    assert log.completed and nrmse_deg(eight.desired(8), log.measured) < 1.0
