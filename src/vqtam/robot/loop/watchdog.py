"""The loop's own deadlines: a driver's ``read`` or ``command`` that blocks cannot hang it.

A :class:`~vqtam.robot.Plant` promises that ``read(timeout)`` returns within ``timeout`` seconds
(``None`` when nothing arrived) and that ``command`` (or ``track``) returns once the motion is
done. A faulty driver may block anyway (a lost socket, a wait without a deadline, a controller
that never reports the motion done). A robot controller's watchdog does not trust the driver:
:class:`Watchdog` calls the driver on one long-lived worker thread and waits for it at most
the deadline; a call that has not returned by then is a stop of the loop (``feedback_timeout``
for a read, ``plant_error`` for a command), which then holds the arm. The blocked worker is a
daemon thread: it ends when the driver's call returns, and never runs another call; the hold
after a stop then runs on a fresh daemon thread, under the same deadline, so that a driver
blocked for good still lets the loop write its log.

Deadlines: a read waits ``timeout * GRACE_FACTOR + GRACE_S`` (so that a driver's own ``None``
comes first); a command waits ``command_timeout`` (``Supervisor(command_timeout=...)``, wall
seconds: how long the slowest legitimate motion of one step may take).

Without a timeout the loop calls the driver directly; so it does for the plants that are
vqtam's own simulators (:func:`is_simulator`: the simulated arms' own methods, not a
subclass's override, or any plant with ``read_never_blocks = True``, an in-process
simulator). The hand-over to the worker costs tens of microseconds per call on a loaded 2-core
machine (docs/robot.md gives the measured figure), which the simulators need not pay.
"""

from __future__ import annotations

import threading
from typing import Any

__all__ = ["GRACE_FACTOR", "GRACE_S", "ReadWatchdog", "Watchdog", "is_simulator"]

GRACE_FACTOR = 1.1  # wait timeout * GRACE_FACTOR + GRACE_S for the driver's own answer
GRACE_S = 0.01


def _simulator_methods(name: str) -> list[Any]:
    import sys

    from ..plants.dynamic import DynamicArm
    from ..plants.kinematic import KinematicArm

    found = [getattr(KinematicArm, name, None), getattr(DynamicArm, name, None)]
    mujoco_plant = sys.modules.get("vqtam.robot.plants.mujoco.plant")  # never imports mujoco
    if mujoco_plant is not None:
        found.append(getattr(mujoco_plant.MujocoPlant, name, None))
    return [f for f in found if f is not None]


def is_simulator(plant: Any, *methods: str) -> bool:
    """Whether ``plant``'s ``methods`` (default ``read``) are a vqtam simulator's own.

    True for :class:`~vqtam.robot.KinematicArm`, :class:`~vqtam.robot.DynamicArm` and
    :class:`~vqtam.robot.plants.mujoco.MujocoPlant` (and their presets) unless a subclass overrides
    the method, and for ``read`` of any plant with ``read_never_blocks = True``. A simulator
    neither blocks nor lies; a driver may do both.
    """
    methods = methods or ("read",)
    for name in methods:
        if name == "read" and getattr(plant, "read_never_blocks", False) is True:
            continue
        own = getattr(type(plant), name, None)
        if own is None or not any(own is f for f in _simulator_methods(name)):
            return False
    return True


class Watchdog:
    """Call the driver's ``read`` and ``command``/``track`` under deadlines the loop enforces.

    Parameters
    ----------
    plant : Plant
    timeout : float or None
        Seconds a read may take; None: reads are direct calls.
    command_timeout : float or None, default=None
        Seconds a command (or track) may take; None: commands are direct calls.

    Attributes
    ----------
    direct : bool
        ``read`` is called directly (no timeout, or a simulator's read).
    direct_command : bool
        ``command``/``track`` are called directly (no command timeout, or a simulator's).
    expired : bool
        A call did not return in time (the worker may still be blocked in it).
    """

    def __init__(self, plant: Any, timeout: float | None, command_timeout: float | None = None):
        self.plant = plant
        self.timeout = timeout
        self.command_timeout = command_timeout
        self.direct = timeout is None or is_simulator(plant, "read")
        self.direct_command = command_timeout is None or is_simulator(
            plant, "command", "track", "hold"
        )
        self.expired = False
        self._thread: threading.Thread | None = None
        self._request = threading.Event()
        self._done = threading.Event()
        self._closed = False
        self._job: tuple = ()
        self._result: Any = None
        self._error: BaseException | None = None

    @property
    def deadline(self) -> float:
        """Seconds the loop waits for a read (the timeout and a small grace)."""
        return float("inf") if self.timeout is None else self.timeout * GRACE_FACTOR + GRACE_S

    def _work(self) -> None:
        while True:
            self._request.wait()
            self._request.clear()
            if self._closed:
                return
            fn, args = self._job
            try:
                self._result, self._error = fn(*args), None
            except BaseException as exc:  # handed to the loop's thread
                self._result, self._error = None, exc
            self._done.set()

    def _call(self, deadline: float, fn, *args) -> tuple[bool, Any]:
        if self.expired:
            return False, None
        if self._thread is None:
            self._thread = threading.Thread(target=self._work, name="vqtam-driver", daemon=True)
            self._thread.start()
        self._job = (fn, args)
        self._done.clear()
        self._request.set()
        if not self._done.wait(deadline):
            self.expired = True
            return False, None
        if self._error is not None:
            error, self._error = self._error, None
            raise error
        return True, self._result

    def read(self) -> tuple[bool, Any]:
        """``(True, measurement)``, or ``(False, None)`` when the deadline passed.

        Raises what the driver's ``read`` raised.
        """
        if self.direct:
            return True, self.plant.read(self.timeout)
        return self._call(self.deadline, self.plant.read, self.timeout)

    def write(self, fn, *args) -> bool:
        """Call ``fn(*args)`` (a command or track of the plant); False when the deadline passed.

        Raises what ``fn`` raised.
        """
        if self.direct_command:
            fn(*args)
            return True
        return self._call(self.command_timeout, fn, *args)[0]

    def hold(self, setpoint) -> str | None:
        """``plant.hold(setpoint)`` under the command deadline; None, or why it did not hold.

        Raises what the driver's ``hold`` raised (KeyboardInterrupt included).
        """
        if self.direct_command:
            self.plant.hold(setpoint)
            return None
        box: dict[str, BaseException] = {}

        def run() -> None:
            try:
                self.plant.hold(setpoint)
            except BaseException as exc:
                box["error"] = exc

        t = threading.Thread(target=run, name="vqtam-hold", daemon=True)
        t.start()
        t.join(self.command_timeout)
        if t.is_alive():
            return f"the plant's hold() had not returned after {self.command_timeout:g} s"
        if "error" in box:
            raise box["error"]
        return None

    def close(self) -> None:
        """Let the worker end (at once if idle, when its call returns if blocked)."""
        self._closed = True
        self._request.set()


class ReadWatchdog(Watchdog):
    """:class:`Watchdog` for reads only (commands are direct calls)."""

    def __init__(self, plant: Any, timeout: float | None) -> None:
        super().__init__(plant, timeout, None)
