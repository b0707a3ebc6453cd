"""semesh.eval against the command line's `semesh eval ... --json`, and Ctrl-C in semesh.run."""
import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import semesh
from conftest import SOURCE_DIR, cli, demo_overrides


@pytest.fixture(scope="module")
def demo_run(recording, tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    demo = os.path.join(SOURCE_DIR, "configs", "demo.yaml")
    # Its own odometry (lio), so that the trajectory and the alignment have something to say.
    overrides = [s for s in demo_overrides(recording) if not s.startswith("odometry.")]
    return semesh.run(demo, out=out, set=overrides), out


def test_eval_traj_and_mesh_and_panoptic_are_the_command_lines(demo_run, recording, tmp_path):
    result, out = demo_run
    gt_traj = recording / "gt_trajectory.tum"
    cli("eval", "traj", "--est", out / "trajectory.tum", "--gt", gt_traj, "--json", tmp_path / "t.json")
    t = semesh.eval.traj(out / "trajectory.tum", gt_traj)
    assert t == json.loads((tmp_path / "t.json").read_text())
    cli("eval", "mesh", "--mesh", out / "mesh.ply", "--gt", recording / "gt_points.ply", "--samples", 50000, "--align", tmp_path / "t.json",
        "--json", tmp_path / "m.json")
    # The mesh handed over as arrays scores as the file does; the alignment as eval traj's dict.
    m = semesh.eval.mesh(result.mesh, recording / "gt_points.ply", samples=50000, align=t)
    assert m == json.loads((tmp_path / "m.json").read_text())
    assert m["at_tau"]["f1_percent"] > 50
    # Completeness of what the LiDAR observed, as --observed-gt.
    cli("eval", "mesh", "--mesh", out / "mesh.ply", "--gt", recording / "gt_points.ply", "--samples", 50000, "--align", tmp_path / "t.json",
        "--observed-gt", recording / "gt_observed.ply", "--observed-radius", 0.08, "--json", tmp_path / "o.json")
    o = semesh.eval.mesh(result.mesh, recording / "gt_points.ply", samples=50000, align=t, observed_gt=recording / "gt_observed.ply",
                         observed_radius=0.08)
    assert o == json.loads((tmp_path / "o.json").read_text())
    assert o["gt_points_unobserved"] > 0 and o["at_tau"]["comp_percent"] > m["at_tau"]["comp_percent"]
    cli("eval", "panoptic", "--mesh", out / "mesh.ply", "--gt", recording / "gt_mesh.ply", "--align", tmp_path / "t.json",
        "--json", tmp_path / "p.json")
    p = semesh.eval.panoptic(out / "mesh.ply", recording / "gt_mesh.ply", align=np.array(t["T_gt_est"]).reshape(4, 4))
    assert p == json.loads((tmp_path / "p.json").read_text())
    with pytest.raises(semesh.DataError, match="nowhere.tum"):
        semesh.eval.traj(tmp_path / "nowhere.tum", gt_traj)


def rotation_of(q):
    """The rotation matrix of a unit quaternion (x, y, z, w), as TUM files store it."""
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_poses_alignment_is_the_least_squares_fit_of_positions_and_orientations(demo_run, recording):
    # Computed here with numpy from the two TUM files: each estimated pose with the nearest
    # ground-truth pose in time, then the rigid transform that best fits the centred
    # positions and the orientations (weight 1 m^2 each), by one SVD.
    _, out = demo_run
    est = np.loadtxt(out / "trajectory.tum", ndmin=2)
    gt = np.loadtxt(recording / "gt_trajectory.tum", ndmin=2)
    nearest = [int(np.argmin(np.abs(gt[:, 0] - stamp))) for stamp in est[:, 0]]
    assert max(abs(gt[j, 0] - e[0]) for j, e in zip(nearest, est)) < 0.01
    p, q = est[:, 1:4], gt[nearest, 1:4]
    M = (q - q.mean(0)).T @ (p - p.mean(0))
    for e, j in zip(est, nearest):
        M += rotation_of(gt[j, 4:8]) @ rotation_of(e[4:8]).T
    U, _, Vt = np.linalg.svd(M)
    R = U @ np.diag([1, 1, np.sign(np.linalg.det(U @ Vt))]) @ Vt
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, q.mean(0) - R @ p.mean(0)
    got = np.array(semesh.eval.traj(out / "trajectory.tum", recording / "gt_trajectory.tum", align="poses")["T_gt_est"]).reshape(4, 4)
    assert np.allclose(got, T, atol=1e-9), (got, T)


def test_ctrl_c_finishes_the_scan_writes_what_was_built_and_raises(tmp_path):
    # A slow test source (200 scans, 50 ms each) in a child Python, stopped after 1.5 s.
    script = textwrap.dedent(f"""
        import semesh, sys
        pipeline = {{"source": {{"plugin": "test_source", "scans": 200, "sleep_ms": 50}}, "odometry": {{"plugin": "test_odometry"}},
                    "exporters": [{{"plugin": "test_exporter"}}]}}
        print("started", flush=True)
        try:
            semesh.run(pipeline, out={str(tmp_path / "out")!r})
        except KeyboardInterrupt as e:
            print("interrupted:", e, flush=True)
            sys.exit(130)
        sys.exit(0)
        """)
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert child.stdout.readline().strip() == "started"
    for _ in range(300):  # the run is under way once its output folder exists
        if (tmp_path / "out").exists():
            break
        time.sleep(0.1)
    time.sleep(1.5)
    child.send_signal(signal.SIGINT)
    output, _ = child.communicate(timeout=60)
    assert child.returncode == 130, output
    assert "interrupted after" in output and str(tmp_path / "out") in output, output
    exported = (tmp_path / "out" / "test_export.txt").read_text()
    assert exported.startswith("poses ") and exported != "poses 200\n"
    assert json.loads((tmp_path / "out" / "report.json").read_text())["interrupted"] is True
