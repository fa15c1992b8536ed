"""Files of the robot loop: reproduction logs (CSV, NPZ), the crash journal, ROS 2 bags.

Logs
----
``.csv``: ``#`` comment lines with the format, the units and the stop (JSON values), then a
header row and one row per step::

    step, timestamp_s, step_time_s, model_time_s, supervisor_time_s, plant_time_s,
    setpoint1_rad .. setpointN_rad, measured1_rad .. measuredN_rad, ee_x_m, ee_y_m, ee_z_m

``.npz``: one array per field plus a JSON metadata entry (never pickle). Both are written
atomically (:func:`vqtam.io.atomic_open`). :func:`vqtam.io.read_trajectory` also reads the
CSV table, since it skips the comments.

Journal
-------
While a reproduction runs with a ``log_path``, every complete step is appended and flushed to
``<log_path>.journal.csv`` (the CSV log format, ``stop_reason`` ``"incomplete"``); when the
run ends the log is written and the journal removed. After a crash the journal holds every
step that completed; :func:`read_log` reads it.

Bags
----
Teaching from a recorded demonstration: :func:`read_joint_state_bag` reads the
``sensor_msgs/msg/JointState`` messages of a ROS 2 (or ROS 1) bag through the ``rosbags``
library, without a ROS installation; :func:`write_joint_state_bag` writes one.

The three live in :mod:`vqtam.robot.files.logfile`, :mod:`vqtam.robot.files.journal` and
:mod:`vqtam.robot.files.bags`; this module gathers them under one name.
"""

from __future__ import annotations

from .bags import read_joint_state_bag, write_joint_state_bag
from .journal import LogJournal, journal_path
from .logfile import LOG_FORMAT, LOG_FORMAT_VERSION, MAX_JOINTS, read_log, write_log

__all__ = [
    "LOG_FORMAT",
    "LOG_FORMAT_VERSION",
    "MAX_JOINTS",
    "LogJournal",
    "journal_path",
    "read_joint_state_bag",
    "read_log",
    "write_joint_state_bag",
    "write_log",
]
