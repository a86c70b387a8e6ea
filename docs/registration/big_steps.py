#!/usr/bin/env python3
"""Tables of docs/registration/big_steps.sh: per group (background x size) and estimator, the
registration error of every frame pair against the exact ego-motion (`egotrack eval --gt-ego`,
mean grid error) and the tracks' detection scores (`egotrack eval --gt --tracks`, IoU 0.5,
over the processed frames).

  big_steps.py [--egotrack BIN] [--stride N] OUT GROUP...

Columns: pairs; "< 1 px": share of pairs registered within 1 px mean grid error and written
ok=1; "false ok": share wrong by more than 1 px while written ok=1; "not ok": share written
ok=0 (the filter coasts there); median error of the ok pairs; F1 pooled over the group's
sequences (from summed TP/FP/FN) and the lowest sequence F1."""
import argparse
import json
import os
import subprocess
import sys


def run_json(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def frame_count(seq):
    return len([f for f in os.listdir(seq) if f.startswith("frame_")])


def size_of(group):
    return group.split("-")[-1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--egotrack", default="build/bin/egotrack")
    ap.add_argument("--stride", type=int, default=1)
    ap.add_argument("out")
    ap.add_argument("groups", nargs="+")
    a = ap.parse_args()
    print("| group | estimator | pairs | < 1 px | false ok (> 1 px, ok=1) | not ok | median px (ok) | F1 pooled | F1 min |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for g in a.groups:
        seqdir = os.path.join(a.out, "seq", g)
        report = os.path.join(a.out, "report-" + g)
        seqs = sorted(os.listdir(seqdir))
        methods = sorted(os.listdir(os.path.join(report, seqs[0])))
        for m in methods:
            pairs = good = false_ok = not_ok = 0
            errors = []
            tp = fp = fn = 0
            f1s = []
            for s in seqs:
                sd = os.path.join(seqdir, s)
                md = os.path.join(report, s, m)
                reg = run_json([a.egotrack, "-q", "eval", "--gt-ego", os.path.join(sd, "ego_gt.csv"), "--ego",
                                os.path.join(md, "ego.csv"), "--size", size_of(g), "--json"])["registration"]
                for f in reg["per_frame"]:
                    pairs += 1
                    if f["ok"]:
                        errors.append(f["mean"])
                        if f["mean"] <= 1.0:
                            good += 1
                        else:
                            false_ok += 1
                    else:
                        not_ok += 1
                n = frame_count(sd)
                frames = ",".join(str(i) for i in range(1, n + 1, a.stride))
                det = run_json([a.egotrack, "-q", "eval", "--gt", os.path.join(sd, "gt.txt"), "--tracks",
                                os.path.join(md, "tracks.txt"), "--frames", frames, "--json"])["detection"]
                tp += det["tp"]
                fp += det["fp"]
                fn += det["fn"]
                f1s.append(det["f1"])
            errors.sort()
            med = errors[len(errors) // 2] if errors else float("nan")
            f1 = 2 * tp / max(1, 2 * tp + fp + fn)
            print(f"| {g} | {m} | {pairs} | {good / max(1, pairs):.1%} | {false_ok / max(1, pairs):.1%} | "
                  f"{not_ok / max(1, pairs):.1%} | {med:.3f} | {f1:.3f} | {min(f1s):.3f} |")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
