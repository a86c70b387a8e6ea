#!/usr/bin/env python3
"""Where the walkers are lost: clusters against tracks, per walker-frame.

  cluster_check.py RUN_NAME SCENE_DIR...

Each SCENE_DIR holds scene/gt.txt (docs/parallax/score.sh's layout) and RUN_NAME/f.json, the
per-frame JSON of `egotrack track ... --json RUN_NAME/f.json`. For every scored walker-frame
(gt.txt flag 1) it finds the best cluster box and the best confirmed track box (IoU) and sorts
the walker-frame into: hit (cluster IoU >= 0.5), merged (the best cluster, IoU in (0.1, 0.5),
also covers 30 % of another object of that frame), partial (it covers under 60 % of the
walker), other, miss (no cluster with IoU > 0.1), none (no cluster in the frame). Prints the
counts per scene and in all, with the confirmed tracks' hits beside the clusters'."""
import json
import sys


def iou(a, b):
    ix = max(0.0, min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = a[2] * a[3] + b[2] * b[3] - inter
    return inter / union if union > 0 else 0.0


def overlap(a, b):
    ix = max(0.0, min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1]))
    return ix * iy


def check(scene, run):
    scored, every = {}, {}
    for line in open(f"{scene}/scene/gt.txt"):
        f = line.strip().split(",")
        box = [float(v) for v in f[2:6]]
        every.setdefault(int(f[0]), []).append(box)
        if int(f[6]) == 1:
            scored.setdefault(int(f[0]), []).append(box)
    counts = {k: 0 for k in ("walker-frames", "hit", "merged", "partial", "other", "miss", "none", "track hit")}
    for line in open(f"{scene}/{run}/f.json"):
        d = json.loads(line)
        frame = d["frame"]
        clusters = [c["box"] for c in d.get("clusters", [])]
        tracks = [t["box"] for t in d.get("tracks", []) if t.get("state") == "confirmed"]
        for g in scored.get(frame, []):
            counts["walker-frames"] += 1
            counts["track hit"] += max((iou(g, t) for t in tracks), default=0.0) >= 0.5
            if not clusters:
                counts["none"] += 1
                continue
            best, c = max((iou(g, c), c) for c in clusters)
            if best >= 0.5:
                kind = "hit"
            elif best <= 0.1:
                kind = "miss"
            elif any(o is not g and overlap(o, c) > 0.3 * o[2] * o[3] for o in every[frame]):
                kind = "merged"
            elif overlap(g, c) < 0.6 * g[2] * g[3]:
                kind = "partial"
            else:
                kind = "other"
            counts[kind] += 1
    return counts


def main():
    run, scenes = sys.argv[1], sys.argv[2:]
    total = {}
    for s in scenes:
        c = check(s, run)
        print(s, " ".join(f"{k} {v}" for k, v in c.items()))
        for k, v in c.items():
            total[k] = total.get(k, 0) + v
    print("all", " ".join(f"{k} {v}" for k, v in total.items()))


if __name__ == "__main__":
    main()
