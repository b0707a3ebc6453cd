"""semesh.Map: the label-aware TSDF fed from NumPy, against the pipeline on the same scans."""
import glob
import os
import types

import numpy as np
import pytest

import semesh
from conftest import SOURCE_DIR, demo_overrides, write_pcd


@pytest.fixture(scope="module")
def deskewed(recording, tmp_path_factory):
    """The recording's scans as the demo pipeline fused them (deskewed, in the LiDAR frame at
    each scan's stamp, with their labels) and the LiDAR's poses at those stamps."""
    out = tmp_path_factory.mktemp("labelled")
    run = semesh.run(os.path.join(SOURCE_DIR, "configs", "demo.yaml"), out=out,
                     set=demo_overrides(recording) + ["transfer.write_labelled=true"], keep_map=False)
    T_I_L = np.array([[float(x) for x in line.split("[", 1)[1].rsplit("]", 1)[0].split(",")]
                      for line in open(recording / "lidar_imu.yaml") if line.startswith("- [")])
    # labelled/<scan stamp>.pcd in scan order; the trajectory holds each scan's pose at its
    # end, the time its deskewed points are expressed at.
    stamps, T_W_I = semesh.read_trajectory(out / "trajectory.tum")
    files = sorted(glob.glob(str(out / "labelled" / "*.pcd")))
    assert len(files) == len(stamps) == run.report["scans"] > 10
    scans = [(int(s), semesh.read_pcd(f), T @ T_I_L) for f, s, T in zip(files, stamps, T_W_I)]
    # with the demo's own mesh of these scans (0.15 m voxels)
    return types.SimpleNamespace(scans=scans, run_mesh=run.mesh)


def test_map_integrate_gives_the_mesh_of_the_folder_pipeline_on_the_same_scans(deskewed, tmp_path):
    # The scans as a folder recording (x y z only) with the LiDAR's poses written exactly.
    lidar = tmp_path / "rec" / "lidar"
    lidar.mkdir(parents=True)
    with open(tmp_path / "poses.tum", "w") as poses:
        for stamp, scan, T in deskewed.scans:
            write_pcd(lidar / f"{stamp}.pcd", np.stack([scan["x"], scan["y"], scan["z"]], axis=1))
            q = _quaternion(T[:3, :3])
            poses.write(f"{stamp // 10**9}.{stamp % 10**9:09d} " + " ".join(repr(float(v)) for v in (*T[:3, 3], *q)) + "\n")
    pipeline = {
        "source": {"plugin": "folder", "path": str(tmp_path / "rec"), "lidar_only": True, "point_time": "none", "min_range": 0.0},
        "odometry": {"plugin": "trajectory_file", "path": str(tmp_path / "poses.tum"), "deskew": False},
        "map": {"voxel_size": 0.1},
        "integrator": {"plugin": "semantic_tsdf"},
        "mesher": {"plugin": "marching_cubes"},
        "exporters": [{"plugin": "ply"}],
    }
    expected = semesh.run(pipeline, keep_map=False).mesh
    # The same scans from NumPy, with the poses as trajectory_file reads them.
    stamps, poses = semesh.read_trajectory(tmp_path / "poses.tum")
    volume = semesh.Map(voxel_size=0.1)
    for (stamp, scan, _), s, T in zip(deskewed.scans, stamps, poses):
        assert s == stamp
        volume.integrate(np.stack([scan["x"], scan["y"], scan["z"]], axis=1), T)
    mesh = volume.extract_mesh()
    assert volume.scans == len(deskewed.scans) and len(mesh.faces) > 10000
    np.testing.assert_array_equal(mesh.faces, expected.faces)
    np.testing.assert_array_equal(mesh.vertices, expected.vertices)
    np.testing.assert_array_equal(mesh.normals, expected.normals)


def test_labels_reach_the_mesh_as_in_the_pipeline_and_a_saved_map_meshes_the_same(deskewed, tmp_path):
    # The demo's labelled scans with labels, instances and scores: the mesh carries the
    # classes the pipeline's did (the poses come through trajectory.tum's 9 decimals, so
    # the two agree in share, not bit for bit).
    volume = semesh.Map(voxel_size=0.15)
    for _, scan, T in deskewed.scans:
        volume.integrate(np.stack([scan["x"], scan["y"], scan["z"]], axis=1), T, labels=scan["label"], instances=scan["instance"],
                         scores=scan["confidence"])
    mesh = volume.extract_mesh()
    run = deskewed.run_mesh
    assert abs(len(mesh.faces) - len(run.faces)) < 0.01 * len(run.faces)
    for cls in np.unique(run.face_labels):
        share, expected = (mesh.face_labels == cls).mean(), (run.face_labels == cls).mean()
        assert abs(share - expected) < 0.01, f"class {cls}: {share:.3f} of the faces, the pipeline's mesh {expected:.3f}"
    assert (mesh.face_labels != 65535).mean() > 0.1 and len(np.unique(mesh.face_instances)) > 3
    volume.save(tmp_path / "m.smap")
    loaded = semesh.Map.load(tmp_path / "m.smap")
    assert loaded.blocks == volume.blocks and loaded.scans == volume.scans
    again = loaded.extract_mesh()
    np.testing.assert_array_equal(again.faces, mesh.faces)
    np.testing.assert_array_equal(again.labels, mesh.labels)


def test_bad_input_raises(deskewed):
    volume = semesh.Map(voxel_size=0.1)
    points = np.zeros((10, 3))
    with pytest.raises(ValueError, match="N x 3"):
        volume.integrate(np.zeros((10, 2)), np.eye(4))
    with pytest.raises(semesh.DataError, match="not orthonormal"):
        volume.integrate(points, np.diag([2.0, 1.0, 1.0, 1.0]))
    with pytest.raises(semesh.DataError, match="non-finite"):
        volume.integrate(points, np.full((4, 4), np.nan))
    with pytest.raises(ValueError, match="labels"):
        volume.integrate(points, np.eye(4), labels=np.zeros(3, dtype=np.uint16))
    with pytest.raises(semesh.ConfigError, match="truncaton_voxels"):
        semesh.Map(integrator={"truncaton_voxels": 3})
    with pytest.raises(semesh.DataError, match="nowhere.smap"):
        semesh.Map.load("nowhere.smap")


def _quaternion(R):
    """x, y, z, w of a rotation matrix (Shepperd's method)."""
    w = np.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = np.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2
    y = np.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2
    z = np.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2
    x = np.copysign(x, R[2, 1] - R[1, 2])
    y = np.copysign(y, R[0, 2] - R[2, 0])
    z = np.copysign(z, R[1, 0] - R[0, 1])
    return x, y, z, w


def test_read_pcd_names_a_file_that_is_not_one(tmp_path):
    (tmp_path / "x.pcd").write_text("hello\n")
    with pytest.raises(semesh.DataError, match="x.pcd"):
        semesh.read_pcd(tmp_path / "x.pcd")


def test_integrate_lets_other_python_threads_run():
    import threading
    import time
    # A dense scan of a plane 2 m ahead at 2 cm voxels: long enough to see other threads run during it.
    u, v = np.meshgrid(np.linspace(-3, 3, 600), np.linspace(-2, 2, 400))
    points = np.stack([np.full(u.size, 2.0), u.ravel(), v.ravel()], axis=1)
    volume = semesh.Map(voxel_size=0.02)
    span = {}
    def fuse():
        span["start"] = time.perf_counter()
        volume.integrate(points, np.eye(4))
        span["end"] = time.perf_counter()
    worker = threading.Thread(target=fuse)
    ticks = []
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
    worker.join()
    assert span["end"] - span["start"] > 0.005, "the scan fused too fast to tell"
    inside = [t for t in ticks if span["start"] + 0.001 < t < span["end"] - 0.001]
    assert len(inside) > 10, "the main thread did not run while the scan was fused: the GIL was held"
    assert volume.blocks > 0
