#!/usr/bin/env python3
"""Panoptic quality from a sample table, computed independently of semesh with numpy.

Usage: panoptic_reference.py SAMPLES.csv THING_IDS OUT.json

SAMPLES.csv is what `semesh eval panoptic --samples-out` writes (gt_class, gt_instance,
pred_class, pred_instance, reconstructed); THING_IDS a comma-separated list of the
thing classes. The rules are Kirillov et al.'s as panopticapi applies them, on samples:
segments are (class, instance) for things and the class for stuff; void is class 65535;
samples on unlabelled faces (predicted void, reconstructed) are left out; a match is an
IoU above 0.5 between segments of one class, the union without the prediction's void
part; an unmatched prediction lying more than half in void is no false positive.
"""
import json
import sys

import numpy as np

VOID = 65535


def main(samples_csv, thing_ids, out_json):
    things = set(int(t) for t in thing_ids.split(',') if t)
    data = np.loadtxt(samples_csv, delimiter=',', skiprows=1, dtype=np.int64, ndmin=2)
    gc, gi, pc, pi, rec = (data[:, k] for k in range(5))
    keep = ~((pc == VOID) & (rec == 1))
    gc, gi, pc, pi = gc[keep], gi[keep], pc[keep], pi[keep]
    thing_mask = lambda c: np.isin(c, list(things))
    gi = np.where(thing_mask(gc), gi, 0)
    pi = np.where(thing_mask(pc), pi, 0)
    gt_seg = gc * (1 << 32) + gi
    pr_seg = pc * (1 << 32) + pi
    gt_void, pr_void = gc == VOID, pc == VOID

    gt_ids, gt_area = np.unique(gt_seg[~gt_void], return_counts=True)
    pr_ids, pr_area = np.unique(pr_seg[~pr_void], return_counts=True)
    gt_area = dict(zip(gt_ids.tolist(), gt_area.tolist()))
    pr_area = dict(zip(pr_ids.tolist(), pr_area.tolist()))
    in_void_ids, in_void = np.unique(pr_seg[gt_void & ~pr_void], return_counts=True)
    in_void = dict(zip(in_void_ids.tolist(), in_void.tolist()))
    both = ~gt_void & ~pr_void
    pairs, inter = np.unique(np.stack([gt_seg[both], pr_seg[both]], axis=1), axis=0, return_counts=True)

    stats = {}
    def cls(seg):
        return int(seg) >> 32
    matched_gt, matched_pr = set(), set()
    for (g, p), n in zip(pairs.tolist(), inter.tolist()):
        if cls(g) != cls(p):
            continue
        iou = n / (gt_area[g] + pr_area[p] - n - in_void.get(p, 0))
        if iou > 0.5:
            s = stats.setdefault(cls(g), [0.0, 0, 0, 0])
            s[0] += iou
            s[1] += 1
            matched_gt.add(g)
            matched_pr.add(p)
    for g in gt_area:
        if g not in matched_gt:
            stats.setdefault(cls(g), [0.0, 0, 0, 0])[3] += 1
    for p, area in pr_area.items():
        if p not in matched_pr and in_void.get(p, 0) / area <= 0.5:
            stats.setdefault(cls(p), [0.0, 0, 0, 0])[2] += 1

    rows = {}
    for c, (iou_sum, tp, fp, fn) in stats.items():
        denominator = tp + 0.5 * fp + 0.5 * fn
        rows[str(c)] = {'pq': iou_sum / denominator if denominator else 0.0, 'sq': iou_sum / tp if tp else 0.0,
                        'rq': tp / denominator if denominator else 0.0, 'tp': tp, 'fp': fp, 'fn': fn, 'thing': c in things}

    def mean(select):
        chosen = [r for r in rows.values() if select(r)]
        return {k: float(np.mean([r[k] for r in chosen])) if chosen else 0.0 for k in ('pq', 'sq', 'rq')}

    out = mean(lambda r: True)
    out['thing'] = mean(lambda r: r['thing'])
    out['stuff'] = mean(lambda r: not r['thing'])
    out['classes'] = rows
    with open(out_json, 'w') as f:
        json.dump(out, f, indent=1)


if __name__ == '__main__':
    main(*sys.argv[1:4])
