#!/usr/bin/env python3
"""Per frame and object, what a strided run lost (docs/tracking.md, "Big steps", session 6).

  losses.py SEQ_ROOT RUN_ROOT STRIDE [FIRST]

SEQ_ROOT holds the sequences (<name>/gt.txt), RUN_ROOT the runs of `egotrack report`
(<name>/two-pass/tracks.txt), e.g. out/strides/syn out/strides/final2/generated-60/stride-6 6.
Every ground-truth object of a processed frame (FIRST, FIRST + STRIDE, ...) is a hit (a
reported box at IoU >= 0.5), weak (best IoU 0.1-0.5) or none; on the first processed frame
(no output) it is "first". "@1" / "@2" count the objects not hit on the next two processed
frames (the confirmation delay), "@later" the rest; fp counts reported boxes at IoU < 0.5 with
every object. Summed over the sequences; boxes are matched greedily by best IoU per object."""
import collections
import os
import sys


def load(path):
    rows = collections.defaultdict(list)
    with open(path) as f:
        for line in f:
            v = line.strip().split(",")
            if len(v) >= 6:
                rows[int(v[0])].append(tuple(map(float, v[2:6])))
    return rows


def iou(a, b):
    x0, y0 = max(a[0], b[0]), max(a[1], b[1])
    x1, y1 = min(a[0] + a[2], b[0] + b[2]), min(a[1] + a[3], b[1] + b[3])
    inter = max(0.0, x1 - x0) * max(0.0, y1 - y0)
    union = a[2] * a[3] + b[2] * b[3] - inter
    return inter / union if union > 0 else 0.0


def main():
    seq_root, run_root, stride = sys.argv[1], sys.argv[2], int(sys.argv[3])
    first = int(sys.argv[4]) if len(sys.argv) > 4 else 1
    count = collections.Counter()
    for name in sorted(os.listdir(seq_root)):
        gt_path = os.path.join(seq_root, name, "gt.txt")
        run_path = os.path.join(run_root, name, "two-pass", "tracks.txt")
        if not (os.path.exists(gt_path) and os.path.exists(run_path)):
            continue
        gt, tracks = load(gt_path), load(run_path)
        for k, f in enumerate(range(first, max(gt) + 1, stride)):
            for g in gt.get(f, []):
                best = max([iou(g, t) for t in tracks.get(f, [])] + [0.0])
                kind = "first" if k == 0 else "hit" if best >= 0.5 else "weak" if best > 0.1 else "none"
                count[kind] += 1
                if kind in ("weak", "none"):
                    count[f"{kind}@{k if k < 3 else 'later'}"] += 1
            for t in tracks.get(f, []):
                if max([iou(g, t) for g in gt.get(f, [])] + [0.0]) < 0.5:
                    count["fp"] += 1
    print(" ".join(f"{k}={v}" for k, v in sorted(count.items())))


if __name__ == "__main__":
    main()
