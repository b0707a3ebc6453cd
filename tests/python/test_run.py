"""semesh.run: the command line's run from Python."""
import os

import numpy as np
import pytest

import semesh
from conftest import SOURCE_DIR, cli, demo_overrides


def test_run_gives_the_mesh_the_command_line_writes(recording, tmp_path):
    demo = os.path.join(SOURCE_DIR, "configs", "demo.yaml")
    sets = demo_overrides(recording)
    args = []
    for s in sets:
        args += ["--set", s]
    cli("run", demo, "--quiet", "--out", tmp_path / "cli", *args)
    result = semesh.run(demo, out=tmp_path / "py", set=sets)
    cli_mesh = (tmp_path / "cli" / "mesh.ply").read_bytes()
    assert (tmp_path / "py" / "mesh.ply").read_bytes() == cli_mesh
    # The arrays handed back are that mesh: written again, the same bytes.
    result.mesh.write_ply(tmp_path / "again.ply")
    assert (tmp_path / "again.ply").read_bytes() == cli_mesh
    m = result.mesh
    assert m.vertices.dtype == np.float64 and m.vertices.shape[1] == 3
    assert m.faces.dtype == np.int32 and m.faces.shape == (result.report["mesh"]["faces"], 3)
    assert m.labels.shape == (len(m.vertices),) and m.face_labels.shape == (len(m.faces),)
    assert set(np.unique(m.labels)) - {65535}, "the demo's mesh carries class labels"
    assert ((m.s_sem >= 0) & (m.s_sem <= 1)).all()
    # The trajectory in TUM order, the report as a dict, the map as a Map.
    assert result.trajectory.shape == (result.report["scans"], 8)
    np.testing.assert_allclose(np.linalg.norm(result.trajectory[:, 4:8], axis=1), 1.0, atol=1e-6)
    assert result.report["real_time_factor"] > 0
    assert isinstance(result.map, semesh.Map)
    assert result.map.blocks == result.report["map"]["blocks"]
    assert result.map.voxel_size == pytest.approx(0.15)


def test_run_takes_a_dict_and_settings_as_a_dict(recording, tmp_path, monkeypatch):
    monkeypatch.chdir(recording.parent)  # a dict's relative paths are the working folder's
    rel = recording.name
    pipeline = {
        "calibration": {"lidar_imu": f"{rel}/lidar_imu.yaml"},
        "source": {"plugin": "rosbag", "path": f"{rel}/recording.bag", "topics": {"lidar": "/os_cloud_node/points"}, "lidar_only": True},
        "odometry": {"plugin": "trajectory_file", "path": f"{rel}/gt_trajectory.tum"},
        "map": {"voxel_size": 0.2},
        "integrator": {"plugin": "semantic_tsdf"},
        "mesher": {"plugin": "marching_cubes"},
        "exporters": [{"plugin": "ply"}],
    }
    coarse = semesh.run(pipeline, keep_map=False)
    finer = semesh.run(pipeline, set={"map.voxel_size": 0.15})
    assert coarse.map is None and coarse.out is None
    assert len(finer.mesh.faces) > len(coarse.mesh.faces) > 1000
    assert finer.report["map"]["voxel_size"] == pytest.approx(0.15)


def test_bad_pipelines_raise_the_command_lines_errors(recording, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("source: {plugin: rosbag, path: nowhere.bag}\nodometry: {plugin: lio}\nmap: {voxel_sise: 0.1}\n")
    with pytest.raises(semesh.ConfigError, match=r"bad.yaml:3.*voxel_sise"):
        semesh.run(bad)
    with pytest.raises(semesh.ConfigError, match="frobnicator"):
        semesh.run({"source": {"plugin": "frobnicator"}, "odometry": {"plugin": "lio"}})
    demo = os.path.join(SOURCE_DIR, "configs", "demo.yaml")
    with pytest.raises(semesh.ConfigError, match="voxel_size"):
        semesh.run(demo, set=demo_overrides(recording) + ["map.voxel_size=-1"])
    truncated = tmp_path / "cut.bag"
    truncated.write_bytes((recording / "recording.bag").read_bytes()[:5000])
    with pytest.raises(semesh.Error, match="cut.bag"):
        semesh.run(demo, set=demo_overrides(recording) + [f"source.path={truncated}"])
    assert issubclass(semesh.ConfigError, semesh.Error) and issubclass(semesh.DataError, semesh.Error)


def test_plugins_lists_every_stage_with_its_parameters():
    plugins = {p["name"]: p for p in semesh.plugins()}
    assert plugins["semantic_tsdf"]["stage"] == "integrator"
    assert plugins["marching_cubes"]["stage"] == "mesher"
    keys = {p["key"] for p in plugins["semantic_tsdf"]["params"]}
    assert {"truncation_voxels", "semantics"} <= keys
    assert all(p["usable"] for p in plugins.values() if not p["name"].startswith("test_"))


def test_the_example_fuses_a_kitti_style_sequence_and_plots_it(tmp_path):
    import subprocess
    import sys
    example = os.path.join(SOURCE_DIR, "examples", "python", "integrate_scans.py")
    from conftest import SEMESH
    r = subprocess.run([sys.executable, example, "--semesh", SEMESH, "--out", str(tmp_path / "mesh.png")], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "triangles" in r.stdout and (tmp_path / "mesh.png").stat().st_size > 20000
