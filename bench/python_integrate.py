#!/usr/bin/env python3
"""Map.integrate from NumPy against the C++ integration of the same scans.

A simulated recording runs through a pipeline with ground-truth poses, masks and label
transfer that writes each scan as it reached the integrator (transfer.write_labelled);
then the same scans, labels and poses go into a semesh.Map from NumPy. Prints, per scan
(median) and in all: the whole Map.integrate call as Python sees it, the integrator's own
C++ time inside it (Map.integrator_seconds), their ratio (the cost of coming from NumPy),
and for context the integrator's time inside the pipeline run (its report.json; there
the bag reader and mask decoder share the cores), and this process's peak memory.

    PYTHONPATH=build/python python3 bench/python_integrate.py [--duration 20] [--beams 32] [--voxel 0.1]
"""
import argparse
import glob
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import semesh


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=20)
    ap.add_argument("--beams", type=int, default=32, choices=(16, 32, 64))
    ap.add_argument("--voxel", type=float, default=0.1)
    ap.add_argument("--seed", type=int, default=21)
    ap.add_argument("--semesh", default=os.path.join(os.path.dirname(__file__), "..", "build", "bin", "semesh"))
    a = ap.parse_args()
    work = tempfile.mkdtemp(prefix="semesh-bench-py-")
    try:
        rec = os.path.join(work, "rec")
        subprocess.run([a.semesh, "sim", "--duration", str(a.duration), "--beams", str(a.beams), "--seed", str(a.seed), "--out", rec],
                       check=True, capture_output=True)
        pipeline = {
            "calibration": {"camchain": f"{rec}/camchain.yaml", "lidar_imu": f"{rec}/lidar_imu.yaml"},
            "source": {"plugin": "rosbag", "path": f"{rec}/recording.bag",
                       "topics": {"lidar": "/os_cloud_node/points", "imu": "/imu/data", "cameras": ["/cam0/image_raw/compressed"]}},
            "odometry": {"plugin": "trajectory_file", "path": f"{rec}/gt_trajectory.tum"},
            "masks": {"plugin": "coco_panoptic", "path": f"{rec}/masks"},
            "transfer": {"plugin": "direct_projection", "write_labelled": True},
            "map": {"voxel_size": a.voxel},
            "integrator": {"plugin": "semantic_tsdf"},
            "run": {"overlap_stages": False},
        }
        out = os.path.join(work, "out")
        result = semesh.run(pipeline, out=out, keep_map=False, quiet=True)
        pipeline_ms = result.report["stage_ms_per_scan"]["integrator"]["median_ms"]
        T_I_L = np.array([[float(x) for x in line.split("[", 1)[1].rsplit("]", 1)[0].split(",")]
                          for line in open(f"{rec}/lidar_imu.yaml") if line.startswith("- [")])
        stamps, T_W_I = semesh.read_trajectory(os.path.join(out, "trajectory.tum"))
        files = sorted(glob.glob(os.path.join(out, "labelled", "*.pcd")))
        assert len(files) == len(stamps), "one labelled scan per pose"
        scans = []
        for f, T in zip(files, T_W_I):
            s = semesh.read_pcd(f)
            scans.append((np.stack([s["x"], s["y"], s["z"]], axis=1), T @ T_I_L, s["label"], s["instance"], s["confidence"]))
        volume = semesh.Map(voxel_size=a.voxel)
        python_ms, cpp_ms = [], []
        for points, pose, labels, instances, scores in scans:
            inside = volume.integrator_seconds
            t0 = time.perf_counter()
            volume.integrate(points, pose, labels=labels, instances=instances, scores=scores)
            python_ms.append(1000 * (time.perf_counter() - t0))
            cpp_ms.append(1000 * (volume.integrator_seconds - inside))
        points = statistics.median(len(s[0]) for s in scans)
        print(f"{len(scans)} scans of {a.beams} x 1024 ({points:.0f} points median), voxel {a.voxel} m")
        print(f"  Map.integrate from NumPy:       {statistics.median(python_ms):7.2f} ms/scan median, {sum(python_ms) / 1000:6.2f} s in all")
        print(f"  its integrator (C++) alone:     {statistics.median(cpp_ms):7.2f} ms/scan median, {sum(cpp_ms) / 1000:6.2f} s in all")
        print(f"  ratio (whole call / C++):       {sum(python_ms) / sum(cpp_ms):7.3f}")
        print(f"  the pipeline run's integrator:  {pipeline_ms:7.2f} ms/scan median (beside the reader thread)")
        print(f"  map: {volume.blocks} blocks, {volume.bytes / 2**20:.0f} MiB; peak RSS of this process "
              f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
