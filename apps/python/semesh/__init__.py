"""semesh from Python: run pipelines, fuse scans into the label-aware TSDF, evaluate.

    import semesh
    result = semesh.run("configs/demo.yaml", set={"vars.recording": "rec"})
    result.mesh.vertices, result.mesh.faces, result.mesh.labels, result.trajectory, result.report

    volume = semesh.Map(voxel_size=0.1)
    volume.integrate(points, pose)            # N x 3 in the sensor frame, 4 x 4 world-from-sensor
    mesh = volume.extract_mesh()

The plugins are the command line's (its search path and SEMESH_PLUGIN_PATH); errors are
semesh.ConfigError (a pipeline, parameter or calibration problem, with file and key) and
semesh.DataError (bad input data, with the file), both semesh.Error. See docs/python.md.
"""
import json
import os
import shutil
import tempfile

import numpy as np

from . import _semesh
from ._semesh import ConfigError, DataError, Error, __version__, plugins

__all__ = ["run", "Map", "Mesh", "RunResult", "read_trajectory", "read_pcd", "plugins", "eval", "Error", "ConfigError", "DataError", "__version__"]


class Mesh:
    """A semantic mesh as NumPy arrays.

    vertices (N x 3 float64), normals (N x 3 float32), colors (N x 3 uint8, the class colours),
    per vertex labels (uint16, 65535 = none), instances (uint32), s_sem and s_geom (float32
    uncertainty scores in [0, 1]); faces (M x 3 int32), per face face_labels and face_instances
    (and face_s_sem, face_s_geom: the means of each face's vertices).
    """

    _FIELDS = ("vertices", "normals", "colors", "labels", "instances", "s_sem", "s_geom", "faces", "face_labels", "face_instances")

    def __init__(self, arrays):
        for k in self._FIELDS:
            setattr(self, k, arrays[k])

    @property
    def face_s_sem(self):
        """Per face: the mean of its vertices' s_sem (the mesh holds the scores per vertex)."""
        return self.s_sem[self.faces].mean(axis=1)

    @property
    def face_s_geom(self):
        """Per face: the mean of its vertices' s_geom."""
        return self.s_geom[self.faces].mean(axis=1)

    def arrays(self):
        return {k: getattr(self, k) for k in self._FIELDS}

    def write_ply(self, path):
        """Writes the mesh as the ply exporter does (binary PLY with labels, instances, scores)."""
        _semesh._write_mesh_ply(self.arrays(), os.fspath(path))

    @classmethod
    def read_ply(cls, path):
        """Reads a mesh that semesh wrote (mesh.ply)."""
        return cls(_semesh._read_mesh_ply(os.fspath(path)))

    def __len__(self):
        return len(self.faces)

    def __repr__(self):
        return f"semesh.Mesh({len(self.vertices)} vertices, {len(self.faces)} faces)"


def _extract_mesh(self, **mesher_params):
    """The mesh of the map as it is now, a Mesh (marching_cubes unless plugin= names another
    mesher; other keywords are the mesher's parameters, as in a pipeline file). The
    integrator first settles what it keeps for the end of the input, as after a run."""
    return Mesh(self._extract_mesh(**mesher_params))


def _save(self, path):
    """Writes the map as a .smap file (`semesh remesh` and `semesh run --load-map` read it)."""
    self._save(os.fspath(path))


def _load(path, integrator=None):
    """A map saved by Map.save or `semesh run --save-map`; integrator: the parameters of the
    integrator that goes on fusing into it (semantic_tsdf's defaults when None)."""
    return _semesh.Map._load(os.fspath(path), integrator)


Map = _semesh.Map
Map.extract_mesh = _extract_mesh
Map.save = _save
Map.load = staticmethod(_load)


class RunResult:
    """What semesh.run returns: mesh (a Mesh, None without a mesher), trajectory (K x 8:
    t, tx, ty, tz, qx, qy, qz, qw of the IMU in the world, TUM order), report (report.json
    as a dict), map (a Map, None with keep_map=False), out (the output folder, None when
    it was a temporary one), scans, interrupted."""

    def __init__(self, raw, map_, out):
        self.mesh = Mesh(raw["mesh"]) if raw["mesh"] is not None else None
        self.trajectory = raw["trajectory"]
        self.report = raw["report"]
        self.scans = raw["scans"]
        self.interrupted = raw["interrupted"]
        self.map = map_
        self.out = out

    def __repr__(self):
        mesh = f"{len(self.mesh.faces)} faces" if self.mesh is not None else "no mesh"
        return f"semesh.RunResult({self.scans} scans, {mesh}, {len(self.trajectory)} poses)"


def read_trajectory(path, format="auto", times=""):
    """A trajectory file as trajectory_file reads it (TUM, or KITTI with its times.txt):
    (stamps, poses), stamps in integer nanoseconds (K), poses world-from-sensor (K x 4 x 4)."""
    return _semesh._read_trajectory(os.fspath(path), format, os.fspath(times))


_PCD_TYPES = {("F", "4"): "<f4", ("F", "8"): "<f8", ("U", "1"): "u1", ("U", "2"): "<u2", ("U", "4"): "<u4", ("I", "1"): "i1",
              ("I", "2"): "<i2", ("I", "4"): "<i4"}


def read_pcd(path):
    """A binary PCD file (a scan, or a labelled scan of transfer.write_labelled: x, y, z,
    label, instance, confidence, ...) as a dict of NumPy columns, one entry per point."""
    with open(path, "rb") as f:
        header = {}
        while True:
            raw = f.readline()
            if not raw:
                raise DataError(f"{path}: error: ends before its DATA line (not a PCD file?)")
            line = raw.decode("ascii", "replace").strip()
            if not line or line.startswith("#"):
                continue
            key, *values = line.split()
            header[key] = values
            if key == "DATA":
                break
        if header["DATA"][0] != "binary":
            raise DataError(f"{path}: error: DATA {header['DATA'][0]}: only binary PCD files are read here")
        fields = []
        for name, size, kind, count in zip(header["FIELDS"], header["SIZE"], header["TYPE"], header["COUNT"]):
            fields.append((name if name != "_" else f"_pad{len(fields)}", _PCD_TYPES[(kind, size)], (int(count),) if int(count) > 1 else ()))
        data = np.frombuffer(f.read(), dtype=np.dtype(fields), count=int(header["POINTS"][0]))
        return {name: data[name] for name, _, _ in fields if not name.startswith("_pad")}


def _overrides(settings):
    if settings is None:
        return []
    if isinstance(settings, dict):
        out = []
        for key, value in settings.items():
            text = value if isinstance(value, str) else json.dumps(value)
            out.append(f"{key}={text}")
        return out
    return [str(s) for s in settings]


def run(pipeline, out=None, set=None, quiet=False, progress=True, keep_map=True):
    """Runs a pipeline as `semesh run` does and returns a RunResult.

    pipeline: a pipeline file, or a dict of one (its relative paths from the working folder).
    out: the output folder (files as the command line writes them); None: a temporary
    folder, removed afterwards. set: overrides, {"stage.key": value} or ["stage.key=value"].
    As `semesh run`: a progress bar while it runs when stderr is a terminal (progress=False:
    none) and the run's summary at the end (quiet=True: neither, and only warnings logged).
    keep_map=False skips handing the map back (it is saved and loaded to be handed back).
    Ctrl-C finishes the scan under way, writes what was built (into `out`; a temporary
    folder is then kept and named) and raises KeyboardInterrupt.
    """
    work = tempfile.mkdtemp(prefix="semesh-run-")
    try:
        base_dir = ""
        if isinstance(pipeline, dict):
            pipeline_file = os.path.join(work, "pipeline.yaml")
            with open(pipeline_file, "w") as f:
                json.dump(pipeline, f, indent=2)  # JSON is YAML
            base_dir = os.getcwd()
        else:
            pipeline_file = os.fspath(pipeline)
        out_dir = os.path.abspath(os.fspath(out)) if out is not None else os.path.join(work, "out")
        map_file = os.path.join(work, "map.smap") if keep_map else ""
        raw = _semesh._run(pipeline_file, base_dir, _overrides(set), out_dir, quiet, progress, map_file)
        if raw["interrupted"]:
            kept = out_dir
            if out is None:
                kept = tempfile.mkdtemp(prefix="semesh-interrupted-")
                shutil.copytree(out_dir, kept, dirs_exist_ok=True)
            raise KeyboardInterrupt(f"semesh.run was interrupted after {raw['scans']} scans; what it built is in {kept}")
        return RunResult(raw, raw["map"], out_dir if out is not None else None)
    finally:
        shutil.rmtree(work, ignore_errors=True)


from . import eval  # noqa: E402  (needs Mesh)
