"""The MuJoCo plant under two OpenBLAS kernels (issue 20): inside a third-party engine, so the
promise is a tolerance, 1e-9 rad over a run of the eight, not bits (measured: identical)."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

SCRIPT = """
import sys
import numpy as np
from vqtam.robot import get_eight
from vqtam.robot.plants.mujoco import MujocoPuma
e = get_eight("vertical_gerono")
plant = MujocoPuma(payload_kg=2.0, q0=e.joints[0])
out = []
for q in e.joints[1:]:
    plant.command(q)
    out.append(plant.read().q)
np.save(sys.argv[1], np.array(out))
"""


def _run(tmp_path: Path, coretype: str | None) -> np.ndarray:
    env = dict(os.environ)
    env.pop("OPENBLAS_CORETYPE", None)
    if coretype:
        env["OPENBLAS_CORETYPE"] = coretype
    out = tmp_path / f"{coretype or 'default'}.npy"
    subprocess.run([sys.executable, "-c", SCRIPT, str(out)], env=env, check=True, timeout=600)
    return np.load(out)


@pytest.mark.slow
@pytest.mark.blas
def test_a_mujoco_run_agrees_under_another_blas_kernel_within_1e_9_rad(tmp_path):
    a, b = _run(tmp_path, None), _run(tmp_path, "Sandybridge")
    assert a.shape == b.shape == (8, 6)
    assert np.abs(a - b).max() <= 1e-9
