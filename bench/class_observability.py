#!/usr/bin/env python3
"""How much of one class's ground truth a run observed, and how far its mesh is from it.

For every ground-truth sample of the class (the simulator's gt_points.ply), two things:
whether the saved map (semesh run --save-map) observed it -- some voxel within one voxel of
it has weight > 0 and |phi| <= one voxel -- and its distance to the mesh (Open3D's
RaycastingScene, an independent implementation). Printed: the share within 5 cm, 5-20 cm
and beyond 20 cm, for all, observed and unobserved samples, by height band, and the mean
signed distance the map holds at observed samples 5-20 cm off.

Used for docs/label_aware_tsdf.md (why thin classes gain less than issue 9 asks):
    build/bin/semesh run configs/ablations/tsdf_semantic_full.yaml --out out/full --save-map out/full/map.smap
    python3 bench/class_observability.py build/demo/recording/gt_points.ply out/full/map.smap out/full/mesh.ply 42

Needs Debian's python3-numpy and python3-open3d. Reads the map as docs/formats.md lays it
out; the CRCs are not checked (semesh itself does that when it loads a map).
"""
import struct
import sys

import numpy as np
import open3d as o3d


def read_gt_points(path):
    raw = open(path, "rb").read()
    end = raw.index(b"end_header\n") + len(b"end_header\n")
    header = raw[:end].decode()
    count = int(next(l for l in header.split("\n") if l.startswith("element vertex")).split()[-1])
    dtype = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("label", "<u2"), ("instance", "<u4")])
    return np.frombuffer(raw[end:end + count * dtype.itemsize], dtype=dtype)


def read_map(path):
    """Voxel size and {block index: 512 voxels} of a .smap file (version 1)."""
    m = open(path, "rb").read()
    if m[:8] != b"SEMESHMP":
        sys.exit(f"{path}: not a semesh map")
    off = 8
    (version,) = struct.unpack_from("<I", m, off)
    if version != 1:
        sys.exit(f"{path}: map format {version}, this script reads 1")
    (voxel,) = struct.unpack_from("<d", m, off + 4)
    _edge, voxel_bytes = struct.unpack_from("<II", m, off + 12)
    (blocks,) = struct.unpack_from("<Q", m, off + 20)
    off += 36  # version, voxel size, edge, voxel bytes, block count, scans
    for _ in range(2):  # class table spec, writer
        (length,) = struct.unpack_from("<I", m, off)
        off += 4 + length
    off += 4  # header CRC
    vdt = np.dtype([("sdf", "<f4"), ("w", "<f4"), ("label", "<u2"), ("inst", "<u2"), ("hl", "<u2", 4), ("hc", "<u2", 4),
                    ("s_sem", "<u2"), ("s_geom", "<u2")])
    assert vdt.itemsize == voxel_bytes
    out = {}
    for _ in range(blocks):
        index = struct.unpack_from("<iii", m, off)
        out[index] = np.frombuffer(m[off + 12:off + 12 + 512 * voxel_bytes], dtype=vdt)
        off += 12 + 512 * voxel_bytes + 4
    return voxel, out


def main():
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    gt_path, map_path, mesh_path, label = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    gt = read_gt_points(gt_path)
    gt = gt[gt["label"] == label]
    points = np.stack([gt["x"], gt["y"], gt["z"]], 1).astype(np.float64)
    voxel, blocks = read_map(map_path)

    def voxel_at(p):
        v = np.floor(p / voxel).astype(int)
        b = tuple(int(c) for c in np.floor_divide(v, 8))
        block = blocks.get(b)
        if block is None:
            return None
        l = v - np.array(b) * 8
        return block[l[0] + 8 * (l[1] + 8 * l[2])]

    offsets = [np.array([dx, dy, dz]) * voxel for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)]
    observed = np.zeros(len(points), bool)
    for i, p in enumerate(points):
        for o in offsets:
            v = voxel_at(p + o)
            if v is not None and v["w"] > 0 and abs(v["sdf"]) <= voxel:
                observed[i] = True
                break
    mesh = o3d.t.geometry.TriangleMesh.from_legacy(o3d.io.read_triangle_mesh(mesh_path))
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(mesh)
    dist = scene.compute_distance(o3d.core.Tensor(points.astype(np.float32))).numpy()

    def line(name, sel):
        d = dist[sel]
        if len(d) == 0:
            return
        print(f"{name:22s} {sel.sum():7d} ({100 * sel.mean():5.1f} %)   within 5 cm {100 * np.mean(d <= 0.05):5.1f} %   "
              f"5-20 cm {100 * np.mean((d > 0.05) & (d < 0.2)):5.1f} %   >= 20 cm {100 * np.mean(d >= 0.2):5.1f} %")

    print(f"class {label}: {len(points)} ground-truth samples, voxel {voxel} m")
    line("all", np.ones(len(points), bool))
    line("observed", observed)
    line("unobserved", ~observed)
    z = points[:, 2]
    for lo, hi in [(0, 0.35), (0.35, 1), (1, 2), (2, 3), (3, 4), (4, 4.6), (4.6, 10)]:
        line(f"observed, z {lo:.2f}-{hi:.2f}", observed & (z >= lo) & (z < hi))
    off = np.where(observed & (dist > 0.05) & (dist < 0.2))[0]
    phis = [v["sdf"] for v in (voxel_at(points[i]) for i in off) if v is not None and v["w"] > 0]
    if phis:
        phis = np.array(phis)
        print(f"map phi at observed samples 5-20 cm off: mean {phis.mean():.3f} m, {100 * np.mean(phis < 0):.0f} % negative")


if __name__ == "__main__":
    main()
