#!/usr/bin/env python3
"""Registration table of docs/registration/weak_background.sh: per estimator, the mean grid
error (`egotrack eval --gt-ego`, 8 px grid) of every frame pair of every sequence against the
exact ego-motion, pooled over the sequences; a pair written ok=0 counts with the warp written
for it (the identity), as in docs/registration.md's tables.

  registration_table.py [--egotrack BIN] SEQDIR REPORTDIR

Columns: pairs; mean, median, 90th percentile and worst of the per-pair mean grid error (px);
pairs within 1 px; pairs written ok=0; the worst sequence's mean."""
import argparse
import json
import os
import struct
import subprocess


def size_of(seq):
    """WIDTHxHEIGHT of the sequence's first PNG frame (from its IHDR header)."""
    first = sorted(f for f in os.listdir(seq) if f.startswith("frame_"))[0]
    with open(os.path.join(seq, first), "rb") as f:
        w, h = struct.unpack(">II", f.read(24)[16:24])
    return f"{w}x{h}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--egotrack", default="build/bin/egotrack")
    ap.add_argument("seqdir")
    ap.add_argument("report")
    a = ap.parse_args()
    seqs = sorted(os.listdir(a.seqdir))
    methods = sorted(os.listdir(os.path.join(a.report, seqs[0])))
    print("| estimator | pairs | mean px | median px | p90 px | worst px | < 1 px | not ok | worst sequence mean px |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for m in methods:
        errors, not_ok, seq_means = [], 0, []
        for s in seqs:
            sd = os.path.join(a.seqdir, s)
            out = subprocess.run([a.egotrack, "-q", "eval", "--gt-ego", os.path.join(sd, "ego_gt.csv"), "--ego",
                                  os.path.join(a.report, s, m, "ego.csv"), "--size", size_of(sd), "--json"],
                                 check=True, capture_output=True, text=True).stdout
            reg = json.loads(out)["registration"]
            e = [f["mean"] for f in reg["per_frame"]]
            not_ok += sum(1 for f in reg["per_frame"] if not f["ok"])
            errors += e
            seq_means.append(sum(e) / max(1, len(e)))
        errors.sort()
        n = len(errors)
        print(f"| {m} | {n} | {sum(errors) / max(1, n):.3f} | {errors[n // 2]:.3f} | {errors[int(0.9 * (n - 1))]:.3f} | "
              f"{errors[-1]:.3f} | {sum(1 for x in errors if x <= 1.0) / max(1, n):.1%} | {not_ok} | {max(seq_means):.3f} |")


if __name__ == "__main__":
    main()
