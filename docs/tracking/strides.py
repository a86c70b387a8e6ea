#!/usr/bin/env python3
"""Tables of docs/tracking/strides.sh: per sequence group and stride, recall / F1 pooled over
the group's sequences (summed TP / FP / FN of `egotrack report`'s per-sequence tables, IoU 0.5,
scored on the ground-truth frames that were processed), and the ground-truth frames scored.

  strides.py OUT VARIANT...

Reads OUT/<variant>/<group>/stride-<N>/report.md. The last column of a group says whether
both strides are within 0.15 of stride 1 in recall and F1 (issue 15's bar)."""
import os
import re
import sys


def sequences(report_md):
    """{sequence: (scored frames, tp, fp, fn)} from the per-sequence sections."""
    out = {}
    name = None
    with open(report_md) as f:
        lines = f.read().splitlines()
    for i, line in enumerate(lines):
        if line.startswith("## "):
            name = line[3:].strip()
        elif name and line.startswith("| method | scored frames"):
            row = [c.strip() for c in lines[i + 2].strip("|").split("|")]
            out[name] = (int(row[1]), int(row[4]), int(row[5]), int(row[6]))
            name = None
    return out


def pooled(seqs):
    scored = sum(s[0] for s in seqs.values())
    tp = sum(s[1] for s in seqs.values())
    fp = sum(s[2] for s in seqs.values())
    fn = sum(s[3] for s in seqs.values())
    recall = tp / max(1, tp + fn)
    f1 = 2 * tp / max(1, 2 * tp + fp + fn)
    return scored, recall, f1


def main():
    out, variants = sys.argv[1], sys.argv[2:]
    for v in variants:
        vdir = os.path.join(out, v)
        print(f"\n{v}:\n")
        print("| group | stride 1 recall / F1 | stride 6 | stride 15 | GT frames scored (1 / 6 / 15) | bar |")
        print("|---|---|---|---|---|---|")
        for g in sorted(os.listdir(vdir)):
            cells, frames, res = [], [], {}
            for n in (1, 6, 15):
                md = os.path.join(vdir, g, f"stride-{n}", "report.md")
                if not os.path.exists(md):
                    cells.append("–")
                    frames.append("–")
                    continue
                scored, recall, f1 = pooled(sequences(md))
                res[n] = (recall, f1)
                cells.append(f"{recall:.3f} / {f1:.3f}")
                frames.append(str(scored))
            ok = "–"
            if len(res) == 3:
                ok = "met" if all(res[1][k] - res[n][k] <= 0.15 for n in (6, 15) for k in (0, 1)) else "not met"
            print(f"| {g} | {' | '.join(cells)} | {' / '.join(frames)} | {ok} |")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
