#!/usr/bin/env python3
"""Train semesh's stand-in segmentation model on simulator frames and export it to ONNX.

The model is small on purpose: it exists so that the `onnx_segmenter` mask source has a
model to run in CI and in the demo, not to compete with a foundation model. It learns the
simulator's images (class colour times shading and texture), so its accuracy says nothing
about real images.

Data: recordings written by `semesh sim --write-images` (images/cam0/<stamp>.jpg next to
masks_gt/cam0/<stamp>.{png,json}); see tools/segmodel/README.md for the whole recipe.

Output: the ONNX file, a JSON file with the class list, the input normalisation and the
held-out accuracy, and the same accuracy as a Markdown table.

Reproducible: a fixed seed, deterministic torch kernels and a fixed thread count give the
same weights on the same machine (bit-identical across CPUs is not promised by torch).
"""
import argparse
import json
import pathlib
import random
import sys
import time

import cv2
import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

IGNORE = 255  # training label of void pixels (no segment in the ground truth)
MEAN = [0.485, 0.456, 0.406]  # ImageNet statistics, RGB, as real backbones use
STD = [0.229, 0.224, 0.225]


def read_frames(recording: pathlib.Path):
    """(image path, panoptic PNG path, JSON path) for every frame of every camera that has
    all three."""
    cameras = sorted(p.name for p in (recording / "images").glob("cam*") if p.is_dir())
    if not cameras:
        sys.exit(f"{recording}: no images/cam*/ (write the recording with `semesh sim --write-images`)")
    frames = []
    for camera in cameras:
        images = sorted((recording / "images" / camera).glob("*.jpg")) + sorted((recording / "images" / camera).glob("*.png"))
        for image in images:
            png = recording / "masks_gt" / camera / (image.stem + ".png")
            meta = recording / "masks_gt" / camera / (image.stem + ".json")
            if png.exists() and meta.exists():
                frames.append((image, png, meta))
    if not frames:
        sys.exit(f"{recording}: no masks_gt/cam*/<stamp>.png matching the images")
    return frames


def class_map(png: pathlib.Path, meta: pathlib.Path) -> np.ndarray:
    """Per-pixel class id (uint16, 65535 = void) from a COCO panoptic PNG and its JSON."""
    bgr = cv2.imread(str(png), cv2.IMREAD_COLOR)
    if bgr is None:
        sys.exit(f"{png}: cannot read the panoptic PNG")
    ids = bgr[..., 2].astype(np.int64) + 256 * bgr[..., 1].astype(np.int64) + 65536 * bgr[..., 0].astype(np.int64)
    out = np.full(ids.shape, 65535, np.uint16)
    for seg in json.loads(meta.read_text())["segments_info"]:
        out[ids == seg["id"]] = seg["category_id"]
    return out


def preprocess(bgr: np.ndarray, width: int, height: int) -> np.ndarray:
    """What the plugin does with `colour_order: rgb`, `scale: 1/255`, `mean`, `std`."""
    small = cv2.resize(bgr, (width, height), interpolation=cv2.INTER_AREA)
    rgb = small[..., ::-1].astype(np.float32) / 255.0
    return ((rgb - np.array(MEAN, np.float32)) / np.array(STD, np.float32)).transpose(2, 0, 1).copy()


def load_set(recordings, width, height):
    images, labels = [], []
    for rec in recordings:
        for image, png, meta in read_frames(pathlib.Path(rec)):
            bgr = cv2.imread(str(image), cv2.IMREAD_COLOR)
            if bgr is None:
                sys.exit(f"{image}: cannot read the image")
            images.append(bgr)
            labels.append(class_map(png, meta))
    return images, labels


def conv_bn_relu(cin, cout, stride=1, dilation=1):
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, padding=dilation, dilation=dilation, bias=False),
                         nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class TinySegmenter(nn.Module):
    """Encoder to 1/8 with dilated context, two skip-connected decoder steps, logits at 1/2
    of the input. Only Conv, BatchNorm (folded at export), ReLU, Resize and Add: operators
    that OpenCV 4.6's ONNX importer reads."""

    def __init__(self, classes: int):
        super().__init__()
        self.enc1 = conv_bn_relu(3, 16, stride=2)
        self.enc2 = nn.Sequential(conv_bn_relu(16, 32, stride=2), conv_bn_relu(32, 32))
        self.enc3 = nn.Sequential(conv_bn_relu(32, 64, stride=2), conv_bn_relu(64, 64, dilation=2), conv_bn_relu(64, 64, dilation=4))
        self.lat2 = nn.Conv2d(64, 32, 1)
        self.dec2 = conv_bn_relu(32, 32)
        self.lat1 = nn.Conv2d(32, 16, 1)
        self.dec1 = conv_bn_relu(16, 16)
        self.head = nn.Conv2d(16, classes, 1)

    def forward(self, x):
        a = self.enc1(x)
        b = self.enc2(a)
        c = self.enc3(b)
        y = self.dec2(F.interpolate(self.lat2(c), scale_factor=2.0, mode="bilinear", align_corners=False) + b)
        y = self.dec1(F.interpolate(self.lat1(y), scale_factor=2.0, mode="bilinear", align_corners=False) + a)
        return self.head(y)


def decode(logits: np.ndarray, size) -> np.ndarray:
    """Argmax at the model's resolution, nearest-neighbour up to the image: as the plugin."""
    labels = logits.argmax(axis=0).astype(np.uint16)
    return cv2.resize(labels, size, interpolation=cv2.INTER_NEAREST)


def evaluate(model, images, labels, class_ids, width, height):
    """Per-class IoU and pixel accuracy on full-resolution ground truth (void ignored)."""
    k = len(class_ids)
    confusion = np.zeros((k, k), np.int64)
    lut = np.full(65536, -1, np.int64)
    for i, c in enumerate(class_ids):
        lut[c] = i
    model.eval()
    with torch.no_grad():
        for bgr, truth in zip(images, labels):
            logits = model(torch.from_numpy(preprocess(bgr, width, height))[None])[0].numpy()
            pred = decode(logits, (truth.shape[1], truth.shape[0])).astype(np.int64)
            t = lut[truth.astype(np.int64)]
            valid = t >= 0
            np.add.at(confusion, (t[valid], pred[valid]), 1)
    tp = np.diag(confusion).astype(np.float64)
    union = confusion.sum(0) + confusion.sum(1) - tp
    iou = {int(class_ids[i]): (float(tp[i] / union[i]) if union[i] > 0 else None) for i in range(k)}
    present = [v for i, v in enumerate(iou.values()) if confusion.sum(1)[i] > 0]
    return {"iou": iou, "pixels": {int(class_ids[i]): int(confusion.sum(1)[i]) for i in range(k)},
            "miou": float(np.mean(present)), "pixel_accuracy": float(tp.sum() / max(confusion.sum(), 1))}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--train", nargs="+", required=True, help="training recordings (semesh sim --write-images)")
    ap.add_argument("--heldout", nargs="+", required=True, help="held-out recordings (other seeds = other halls)")
    ap.add_argument("--out", required=True, help="ONNX file to write; NAME.json and NAME.md go beside it")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--epochs", type=int, default=12)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--lr", type=float, default=3e-3)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    if args.width % 8 or args.height % 8:
        sys.exit("--width and --height must be multiples of 8 (three stride-2 stages)")

    random.seed(args.seed)
    np.random.seed(args.seed)
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    torch.use_deterministic_algorithms(True)
    cv2.setNumThreads(1)

    t0 = time.time()
    train_images, train_labels = load_set(args.train, args.width, args.height)
    held_images, held_labels = load_set(args.heldout, args.width, args.height)
    class_ids = sorted({int(c) for lab in train_labels for c in np.unique(lab) if c != 65535})
    print(f"{len(train_images)} training frames, {len(held_images)} held-out frames, classes {class_ids} "
          f"(loaded in {time.time() - t0:.1f} s)", flush=True)

    lut = np.full(65536, IGNORE, np.uint8)
    for i, c in enumerate(class_ids):
        lut[c] = i
    # Loss at the model input's resolution: nearest-neighbour labels, bilinear logits.
    inputs = torch.from_numpy(np.stack([preprocess(b, args.width, args.height) for b in train_images]))
    targets = torch.from_numpy(np.stack([
        lut[cv2.resize(l, (args.width, args.height), interpolation=cv2.INTER_NEAREST)] for l in train_labels]).astype(np.int64))
    # Rare classes (small things) would otherwise be ignored: inverse square-root frequency.
    counts = np.bincount(targets[targets != IGNORE].numpy().ravel(), minlength=len(class_ids)).astype(np.float64)
    weights = torch.tensor((counts.sum() / np.maximum(counts, 1)) ** 0.5, dtype=torch.float32)
    weights /= weights.mean()

    model = TinySegmenter(len(class_ids))
    steps_per_epoch = (len(inputs) + args.batch - 1) // args.batch
    optimiser = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    schedule = torch.optim.lr_scheduler.OneCycleLR(optimiser, max_lr=args.lr, total_steps=args.epochs * steps_per_epoch)
    generator = torch.Generator().manual_seed(args.seed)
    for epoch in range(args.epochs):
        model.train()
        order = torch.randperm(len(inputs), generator=generator)
        total = 0.0
        for s in range(steps_per_epoch):
            idx = order[s * args.batch:(s + 1) * args.batch]
            x, y = inputs[idx].clone(), targets[idx]
            # Brightness and contrast jitter, and horizontal flips: cheap robustness.
            gain = 1.0 + 0.25 * (torch.rand(len(idx), 1, 1, 1, generator=generator) - 0.5)
            x = x * gain + 0.2 * (torch.rand(len(idx), 1, 1, 1, generator=generator) - 0.5)
            if torch.rand(1, generator=generator).item() < 0.5:
                x, y = x.flip(-1), y.flip(-1)
            logits = F.interpolate(model(x), size=y.shape[-2:], mode="bilinear", align_corners=False)
            loss = F.cross_entropy(logits, y, weight=weights, ignore_index=IGNORE)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            schedule.step()
            total += loss.item()
        print(f"epoch {epoch + 1}/{args.epochs}: loss {total / steps_per_epoch:.4f} ({time.time() - t0:.0f} s)", flush=True)

    result = evaluate(model, held_images, held_labels, class_ids, args.width, args.height)
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    model.eval()
    torch.onnx.export(model, torch.zeros(1, 3, args.height, args.width), str(out), opset_version=11,
                      input_names=["image"], output_names=["class_logits"], do_constant_folding=True)

    categories = pathlib.Path(args.train[0]) / "masks_gt" / "categories.json"
    names = {int(c["id"]): c["name"] for c in json.loads(categories.read_text())} if categories.exists() else {}
    meta = {"model": out.name, "classes": class_ids, "class_names": [names.get(c, str(c)) for c in class_ids],
            "input_size": [args.width, args.height], "colour_order": "rgb", "scale": 1 / 255, "mean": MEAN, "std": STD,
            "output": "class_logits", "output_stride": 2, "seed": args.seed, "epochs": args.epochs,
            "training_recordings": [str(pathlib.Path(r).name) for r in args.train],
            "heldout_recordings": [str(pathlib.Path(r).name) for r in args.heldout],
            "training_frames": len(train_images), "heldout_frames": len(held_images),
            "parameters": int(sum(p.numel() for p in model.parameters())), "training_seconds": round(time.time() - t0, 1),
            "heldout": result}
    out.with_suffix(".json").write_text(json.dumps(meta, indent=2) + "\n")
    rows = ["| class | id | IoU | pixels |", "|---|---|---|---|"]
    for c in class_ids:
        iou = result["iou"][c]
        rows.append(f"| {names.get(c, c)} | {c} | {'-' if iou is None else f'{iou:.3f}'} | {result['pixels'][c]} |")
    rows.append(f"| **mean IoU** | | **{result['miou']:.3f}** | |")
    rows.append(f"| pixel accuracy | | {result['pixel_accuracy']:.3f} | |")
    out.with_suffix(".md").write_text("\n".join(rows) + "\n")
    print("\n".join(rows))
    print(f"wrote {out} ({out.stat().st_size} bytes), {out.with_suffix('.json')}, {out.with_suffix('.md')}")


if __name__ == "__main__":
    main()
