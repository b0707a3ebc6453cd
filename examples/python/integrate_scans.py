#!/usr/bin/env python3
"""Fuse KITTI-style scans with their poses into semesh's TSDF from NumPy, mesh, and plot.

    PYTHONPATH=build/python python3 examples/python/integrate_scans.py SEQUENCE [--out mesh.png]

SEQUENCE holds velodyne/NNNNNN.bin (float32 x, y, z, intensity), times.txt (one stamp in
seconds a scan) and poses.txt: one LiDAR pose a line, 12 numbers (a row-major 3 x 4
world-from-LiDAR, KITTI's layout; KITTI's own poses.txt is the left camera's: convert it
with calib.txt's Tr first, or run configs/kitti.yaml, which does). Without SEQUENCE, one is
made from a short simulated recording (`semesh sim`, its scans deskewed by a pipeline run).
"""
import argparse
import glob
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

import semesh


def make_sequence(folder, semesh_cli):
    """A KITTI-style sequence from `semesh sim`: the scans as the pipeline deskewed them."""
    rec = os.path.join(folder, "rec")
    subprocess.run([semesh_cli, "sim", "--duration", "3", "--beams", "32", "--out", rec], check=True, capture_output=True)
    demo = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "configs", "demo.yaml")
    run = semesh.run(demo, out=os.path.join(folder, "run"), keep_map=False, quiet=True,
                     set={"vars.recording": rec, "odometry.plugin": "trajectory_file", "odometry.path": f"{rec}/gt_trajectory.tum",
                          "transfer.write_labelled": True})
    T_I_L = np.array([[float(x) for x in line.split("[", 1)[1].rsplit("]", 1)[0].split(",")]
                      for line in open(f"{rec}/lidar_imu.yaml") if line.startswith("- [")])
    seq = os.path.join(folder, "sequence")
    os.makedirs(os.path.join(seq, "velodyne"))
    stamps, T_W_I = semesh.read_trajectory(os.path.join(run.out, "trajectory.tum"))
    scans = sorted(glob.glob(os.path.join(run.out, "labelled", "*.pcd")))
    with open(os.path.join(seq, "times.txt"), "w") as times, open(os.path.join(seq, "poses.txt"), "w") as poses:
        for k, (scan, stamp, T) in enumerate(zip(scans, stamps, T_W_I)):
            s = semesh.read_pcd(scan)
            np.stack([s["x"], s["y"], s["z"], s["intensity"]], axis=1).astype(np.float32).tofile(os.path.join(seq, "velodyne", f"{k:06d}.bin"))
            times.write(f"{(stamp - stamps[0]) * 1e-9:.9f}\n")
            poses.write(" ".join(f"{v:.9f}" for v in (T @ T_I_L)[:3].ravel()) + "\n")
    return seq


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sequence", nargs="?", help="a KITTI-style folder (default: one made from a simulated recording)")
    ap.add_argument("--out", default="mesh.png", help="the plot")
    ap.add_argument("--voxel", type=float, default=0.1)
    ap.add_argument("--semesh", default=shutil.which("semesh") or os.path.join(os.path.dirname(__file__), "..", "..", "build", "bin", "semesh"))
    a = ap.parse_args()
    work = tempfile.mkdtemp(prefix="semesh-example-")
    try:
        seq = a.sequence or make_sequence(work, a.semesh)
        # The poses as semesh's trajectory_file reads them (KITTI: 3 x 4 a line, times.txt beside).
        _, poses = semesh.read_trajectory(os.path.join(seq, "poses.txt"), format="kitti", times=os.path.join(seq, "times.txt"))
        scans = sorted(glob.glob(os.path.join(seq, "velodyne", "*.bin")))
        volume = semesh.Map(voxel_size=a.voxel)
        for scan, pose in zip(scans, poses):
            points = np.fromfile(scan, dtype=np.float32).reshape(-1, 4)[:, :3]
            volume.integrate(points, pose)
        mesh = volume.extract_mesh()
        print(f"{volume.scans} scans -> {volume.blocks} blocks ({volume.bytes / 2**20:.0f} MiB), {len(mesh.vertices)} vertices, "
              f"{len(mesh.faces)} triangles")

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        # A top view under the ceiling (faces above 70 % of the height left out, as `semesh
        # view --cut-ceiling` does), lower faces drawn first.
        v = mesh.vertices
        z = v[mesh.faces, 2].mean(axis=1)
        keep = np.argsort(z)[: np.searchsorted(np.sort(z), z.min() + 0.7 * (z.max() - z.min()))]
        fig, ax = plt.subplots(figsize=(7, 7))
        ax.tripcolor(v[:, 0], v[:, 1], mesh.faces[keep], facecolors=z[keep], cmap="viridis", shading="flat")
        ax.plot(poses[:, 0, 3], poses[:, 1, 3], "r-", lw=1.5, label="sensor path")
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(f"{len(mesh.faces)} triangles from {volume.scans} scans, under the ceiling, coloured by height")
        ax.legend(loc="upper right")
        fig.savefig(a.out, dpi=120, bbox_inches="tight")
        print(f"wrote {a.out}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
