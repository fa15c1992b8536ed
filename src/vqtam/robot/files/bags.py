"""Teaching from a recorded demonstration: ROS 2 (or ROS 1) bags of ``sensor_msgs/JointState``.

:func:`read_joint_state_bag` reads the ``sensor_msgs/msg/JointState`` messages of a bag through
the ``rosbags`` library, without a ROS installation; :func:`write_joint_state_bag` writes one.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["read_joint_state_bag", "write_joint_state_bag"]

_JOINT_STATE = "sensor_msgs/msg/JointState"


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def read_joint_state_bag(path, topic: str | None = None, joint_names=None):
    """Joint positions recorded in a bag of ``sensor_msgs/msg/JointState``.

    Parameters
    ----------
    path : path-like
        A ROS 2 bag (the folder with ``metadata.yaml``) or a ROS 1 ``.bag`` file.
    topic : str, optional
        The topic to read; default the only JointState topic in the bag.
    joint_names : sequence of str, optional
        The joints to keep, in this order; default the names of the first message.

    Returns
    -------
    timestamps : ndarray, shape (n_messages,)
        Seconds: the messages' header stamps, or the bag's receive times when those are zero.
    positions : ndarray, shape (n_messages, n_joints)
        Radians (as JointState defines them).
    names : list of str

    Raises
    ------
    FileNotFoundError, ValueError
        A missing path; not a readable bag; no or ambiguous JointState topic; missing joints;
        non-finite positions.
    """
    from rosbags.highlevel import AnyReader

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"bag {path} does not exist")
    try:
        reader = AnyReader([path], default_typestore=_typestore())
        reader.open()
    except Exception as exc:  # rosbags raises its own error types for damaged bags
        raise ValueError(
            f"{path} is not a readable ROS bag ({type(exc).__name__}: {exc})"
        ) from None
    try:
        conns = [c for c in reader.connections if c.msgtype == _JOINT_STATE]
        if topic is not None:
            conns = [c for c in conns if c.topic == topic]
        topics = sorted({c.topic for c in conns})
        if not topics:
            found = sorted({f"{c.topic} ({c.msgtype})" for c in reader.connections})
            want = (
                f"topic {topic!r} of type {_JOINT_STATE}" if topic else f"a {_JOINT_STATE} topic"
            )
            raise ValueError(f"{path} has no {want}; it holds: {', '.join(found) or 'nothing'}")
        if len(topics) > 1:
            raise ValueError(
                f"{path} has several {_JOINT_STATE} topics ({', '.join(topics)}); "
                "choose one with topic="
            )
        names = list(joint_names) if joint_names is not None else None
        stamps, rows = [], []
        for conn, t_ns, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            msg_names = list(msg.name)
            pos = np.asarray(msg.position, dtype=float)
            if names is None:
                names = msg_names or [f"joint{j + 1}" for j in range(len(pos))]
            if msg_names:
                missing = [n for n in names if n not in msg_names]
                if missing:
                    raise ValueError(
                        f"{path}: message {len(rows)} has no joint(s) {missing}; "
                        f"it names {msg_names}"
                    )
                if len(pos) != len(msg_names):
                    raise ValueError(
                        f"{path}: message {len(rows)} has {len(pos)} positions "
                        f"for {len(msg_names)} names"
                    )
                pos = pos[[msg_names.index(n) for n in names]]
            elif len(pos) != len(names):
                raise ValueError(
                    f"{path}: message {len(rows)} has {len(pos)} positions, expected {len(names)}"
                )
            stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            stamps.append(stamp if stamp > 0 else 1e-9 * t_ns)
            rows.append(pos)
    except ValueError:
        raise
    except Exception as exc:
        raise ValueError(
            f"{path}: cannot read the JointState messages ({type(exc).__name__}: {exc})"
        ) from None
    finally:
        reader.close()
    if not rows:
        raise ValueError(f"{path}: topic {topics[0]} has no messages")
    positions = np.vstack(rows)
    if not np.all(np.isfinite(positions)):
        bad = np.argwhere(~np.isfinite(positions))[0]
        raise ValueError(
            f"{path}: message {bad[0]} has a non-finite position for joint {names[bad[1]]!r}"
        )
    return np.asarray(stamps), positions, names


def write_joint_state_bag(
    path, positions, timestamps=None, names=None, topic: str = "/joint_states"
) -> Path:
    """Write joint positions as a ROS 2 bag (sqlite3) of ``sensor_msgs/msg/JointState``.

    Parameters
    ----------
    path : path-like
        The bag folder to create (must not exist).
    positions : array_like, shape (n_messages, n_joints)
        Radians.
    timestamps : array_like, shape (n_messages,), optional
        Seconds, increasing; default 0.1 s apart starting at 1 s.
    names : sequence of str, optional
        Default ``joint1`` ... ``jointN``.
    topic : str, default="/joint_states"

    Returns
    -------
    Path
    """
    from rosbags.rosbag2 import Writer

    from ..._validation import check_array

    pos = check_array(positions, "positions", ndim=2)
    n, nj = pos.shape
    ts = (
        (1.0 + 0.1 * np.arange(n))
        if timestamps is None
        else check_array(timestamps, "timestamps", ndim=1)
    )
    if len(ts) != n:
        raise ValueError(f"timestamps must have {n} values, got {len(ts)}")
    names = [f"joint{j + 1}" for j in range(nj)] if names is None else list(names)
    if len(names) != nj:
        raise ValueError(f"names must have {nj} entries, got {len(names)}")
    store = _typestore()
    JointState = store.types[_JOINT_STATE]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    path = Path(path)
    with Writer(path, version=9) as writer:
        conn = writer.add_connection(topic, _JOINT_STATE, typestore=store)
        for k in range(n):
            sec = math.floor(ts[k])
            nsec = round((ts[k] - sec) * 1e9)
            if nsec >= 1_000_000_000:
                sec, nsec = sec + 1, nsec - 1_000_000_000
            msg = JointState(
                header=Header(stamp=Time(sec=sec, nanosec=nsec), frame_id=""),
                name=names,
                position=np.ascontiguousarray(pos[k], dtype=np.float64),
                velocity=np.zeros(0),
                effort=np.zeros(0),
            )
            writer.write(conn, round(ts[k] * 1e9), store.serialize_cdr(msg, _JOINT_STATE))
    return path
