"""Files: models (.npz arrays + JSON metadata, versioned) and trajectories (CSV, .npy, .npz).

Everything is written atomically: to a temporary file in the target's folder, flushed to disk,
then renamed over the target, so a crash or an interrupt never leaves a half-written file and
never destroys the previous one. A new file gets the mode the umask gives (0644 under the
usual 022); an existing file keeps its mode. A target that is not a regular file (a device, a
FIFO, a folder) is refused. Models are never pickled: loading a file cannot run code.

Reading is guarded the same way for every file: the header of each ``.npy`` array (alone or
inside an ``.npz``) is read first and checked against the file's size and :data:`MAX_BYTES`
before anything is allocated; model metadata must be a JSON object of bounded depth whose
every field has the type and range a fitted model has; a loaded model is checked like a
freshly fitted one (finite weights and statistics, a usable winner mask). Every refusal is a
``ValueError`` whose one-line message names the file and what was expected.

:mod:`vqtam.io.safe` holds the shared rules behind both: files created exclusively, never
through a link (the crash journal), names read from a file kept inside their folder (a
report's manifest), user files read only when regular and bounded, and user input quoted in
a message cut to a readable length.
"""

from __future__ import annotations

from .arrays import (
    MAX_BYTES,
    MAX_CSV_BYTES,
    MAX_MEMBERS,
    MAX_META_BYTES,
    MAX_META_DEPTH,
    parse_metadata,
    read_npy,
    read_npz,
)
from .checks import check_loaded, check_state
from .files import (
    atomic_open,
    check_input_file,
    check_output_path,
    clean_stale_temporaries,
    current_umask,
    pid_alive,
)
from .models import FORMAT_NAME, FORMAT_VERSION, MODEL_KINDS, load, save_model
from .trajectories import csv_has_header, read_trajectory, write_trajectory

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "MAX_BYTES",
    "MAX_CSV_BYTES",
    "MAX_MEMBERS",
    "MAX_META_BYTES",
    "MAX_META_DEPTH",
    "MODEL_KINDS",
    "atomic_open",
    "check_input_file",
    "check_loaded",
    "check_output_path",
    "check_state",
    "clean_stale_temporaries",
    "csv_has_header",
    "current_umask",
    "load",
    "parse_metadata",
    "pid_alive",
    "read_npy",
    "read_npz",
    "read_trajectory",
    "save_model",
    "write_trajectory",
]
