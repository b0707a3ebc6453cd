"""Shared set-up of the Python API's tests: the semesh command beside the module (both
from the build tree, as ctest passes them) and one small simulated recording."""
import os
import subprocess

import numpy as np
import pytest

SEMESH = os.environ.get("SEMESH_CLI", "semesh")
SOURCE_DIR = os.environ.get("SEMESH_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))


def cli(*args, check=True):
    return subprocess.run([SEMESH, *map(str, args)], check=check, capture_output=True, text=True)


@pytest.fixture(scope="session")
def recording(tmp_path_factory):
    """2 s of the simulated hall, 16 x 512, one camera with masks."""
    out = tmp_path_factory.mktemp("rec") / "hall"
    cli("sim", "--duration", 2, "--beams", 16, "--columns", 512, "--cameras", 1, "--seed", 5, "--out", out)
    return out


def demo_overrides(rec):
    """configs/demo.yaml on `rec` with its ground-truth poses (a run in a second or two)."""
    return [f"vars.recording={rec}", "odometry.plugin=trajectory_file", f"odometry.path={rec}/gt_trajectory.tum",
            "map.voxel_size=0.15"]


def write_pcd(path, xyz):
    """x y z float32 as a binary PCD."""
    xyz = np.ascontiguousarray(xyz, dtype="<f4")
    header = ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
              f"WIDTH {len(xyz)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(xyz)}\nDATA binary\n")
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(xyz.tobytes())
