"""The evaluations of `semesh eval`, returning the dicts its --json files hold.

    semesh.eval.traj("out/trajectory.tum", "rec/gt_trajectory.tum")["ate"]["rmse_m"]
    semesh.eval.mesh(result.mesh, "rec/gt_points.ply", align=t["T_gt_est"])["at_tau"]["f1_percent"]
"""
import os
import tempfile

import numpy as np

from . import _semesh

__all__ = ["mesh", "traj", "panoptic"]


def _alignment(align):
    """None, a 4 x 4 array, 16 numbers (row-major), a dict of `eval traj` (T_gt_est) or a file."""
    if align is None:
        return np.eye(4)
    if isinstance(align, (str, os.PathLike)):
        text = open(align).read()
        if "{" in text:
            import json
            return _alignment(json.loads(text))
        return _alignment([float(x) for x in text.split()])
    if isinstance(align, dict):
        for key in ("T_gt_est", "alignment"):
            if key in align:
                return _alignment(align[key])
        raise ValueError("the alignment dict has neither 'T_gt_est' nor 'alignment'")
    a = np.asarray(align, dtype=np.float64)
    if a.size != 16:
        raise ValueError(f"an alignment needs 16 numbers (a 4 x 4), got {a.size}")
    return a.reshape(4, 4)


class _MeshFile:
    """A path for a mesh given as a path or as a semesh.Mesh (written to a temporary PLY)."""

    def __init__(self, mesh):
        self.mesh, self.dir = mesh, None

    def __enter__(self):
        if isinstance(self.mesh, (str, os.PathLike)):
            return os.fspath(self.mesh)
        self.dir = tempfile.TemporaryDirectory(prefix="semesh-eval-")
        path = os.path.join(self.dir.name, "mesh.ply")
        self.mesh.write_ply(path)
        return path

    def __exit__(self, *exc):
        if self.dir is not None:
            self.dir.cleanup()


def mesh(mesh, gt, samples=500000, seed=1, dmax=1.0, tau=0.30, thresholds=(0.03, 0.05, 0.10, 0.20, 0.30), gt_voxel=0.0, crop=False,
         observed_voxel=0.0, align=None, icp=False, distance="points", classes="ade20k", observed_gt=None, observed_radius=0.10):
    """Accuracy, completeness and F1 (per threshold and per class) of a mesh (a path or a
    semesh.Mesh) against a ground-truth mesh or cloud, as `semesh eval mesh --json`.
    observed_gt: completeness only of the ground truth within observed_radius of these
    points (the simulator's gt_observed.ply), as --observed-gt."""
    with _MeshFile(mesh) as path:
        return _semesh._eval_mesh(path, os.fspath(gt), samples, seed, dmax, tau, list(thresholds), gt_voxel, crop, observed_voxel,
                                  _alignment(align), icp, distance, classes, os.fspath(observed_gt) if observed_gt else "",
                                  observed_radius)


def traj(est, gt, align="se3", max_diff=0.01, format="auto", est_times="", gt_times=""):
    """ATE and RPE of a trajectory file against ground truth, as `semesh eval traj --json`."""
    return _semesh._eval_traj(os.fspath(est), os.fspath(gt), align, max_diff, format, os.fspath(est_times), os.fspath(gt_times))


def panoptic(mesh, gt, align=None, density=400.0, max_distance=0.1, seed=1, classes="ade20k"):
    """Panoptic quality (PQ, SQ, RQ per class, things and stuff) of a mesh against a labelled
    ground-truth mesh, as `semesh eval panoptic --json`."""
    with _MeshFile(mesh) as path:
        return _semesh._eval_panoptic(path, os.fspath(gt), _alignment(align), density, max_distance, seed, classes)
