#!/usr/bin/env python3
"""Summarises the reports docs/evidence/measure.sh wrote into OUT: per real clip precision /
recall / F1 at both sizes, their means, the generated sequences' mean F1 per group, and (when
the reports hold both) the particle filter against the threshold detector. Markdown on stdout."""
import os
import sys
from collections import defaultdict


def rows(path):
    """(sequence, method) -> dict of the first table of an `egotrack report` page."""
    out = {}
    if not os.path.exists(path):
        return out
    header = None
    with open(path) as f:
        for line in f:
            if not line.startswith("|"):
                if header:
                    break
                continue
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if header is None:
                header = cells
                continue
            if cells[0].startswith("---"):
                continue
            r = dict(zip(header, cells))
            out[(r["sequence"], r["method"])] = r
    return out


def num(r, key):
    v = r.get(key, "–")
    try:
        return float(v)
    except ValueError:
        return None


def fmt(v):
    return "–" if v is None else f"{v:.3f}"


def main(out):
    full = rows(os.path.join(out, "real-full", "report.md"))
    half = rows(os.path.join(out, "real-half-davis", "report.md"))
    half.update(rows(os.path.join(out, "real-half-fbms", "report.md")))
    syn = rows(os.path.join(out, "synthetic", "report.md"))
    # The particle-filter method measured (measure.sh's METHODS; two-pass by default).
    pf = next((m for t in (full, syn) for (_s, m) in t if m.endswith(" + PF")), "two-pass + PF")
    det = "Fourier-Mellin + threshold"
    has_pp = any("particle precision" in r for r in list(full.values()) + list(syn.values()))

    clips = [s for (s, m) in full if m == pf]
    if clips:
        print("### Real clips (default `egotrack track`)\n")
        cols = "| clip | size | precision | recall | F1 | IDF1 |" + (" particle precision |" if has_pp else "") + " frames/s |"
        print(cols)
        print("|---|---|" + "---:|" * (cols.count("|") - 3))
        means = defaultdict(list)
        for which, table in (("full", full), ("half", half)):
            for c in clips:
                r = table.get((c, pf))
                if not r:
                    continue
                vals = [num(r, "precision"), num(r, "recall"), num(r, "F1"), num(r, "IDF1")]
                if has_pp:
                    vals.append(num(r, "particle precision"))
                means[which].append(vals)
                print(f"| {c} | {which} | " + " | ".join(fmt(v) for v in vals) + f" | {r.get('frames/s', '–')} |")
        for which in ("full", "half"):
            m = means[which]
            if not m:
                continue
            avg = [sum(v[i] for v in m if v[i] is not None) / max(1, sum(v[i] is not None for v in m)) for i in range(len(m[0]))]
            print(f"| **mean** | {which} | " + " | ".join(f"**{fmt(v)}**" for v in avg) + " | |")
        if means["full"] and means["half"]:
            rf = sum(v[1] for v in means["full"]) / len(means["full"])
            rh = sum(v[1] for v in means["half"]) / len(means["half"])
            print(f"\nMean recall: full size {rf:.3f}, half size {rh:.3f}, difference {abs(rf - rh):.3f}.\n")

    if syn:
        print("### Generated sequences (mean F1 per group)\n")
        groups = defaultdict(list)
        for (s, m), r in syn.items():
            if m != pf:
                continue
            cam, size = s.split("-")[0], s.split("-")[1]
            groups[f"{cam} {size}"].append(r)
        print("| group | mean F1 | min F1 | mean IDF1 | mean precision | mean recall |" + (" particle precision |" if has_pp else ""))
        print("|---|---:|---:|---:|---:|---:|" + ("---:|" if has_pp else ""))
        for g in ("mixed 320x240", "shake 320x240", "mixed 640x480", "shake 640x480"):
            rs = groups.get(g, [])
            if not rs:
                continue
            f1 = [num(r, "F1") for r in rs]
            line = (f"| {g} | {sum(f1) / len(f1):.3f} | {min(f1):.3f} | {sum(num(r, 'IDF1') for r in rs) / len(rs):.3f} | "
                    f"{sum(num(r, 'precision') for r in rs) / len(rs):.3f} | {sum(num(r, 'recall') for r in rs) / len(rs):.3f} |")
            if has_pp:
                pp = [num(r, "particle precision") for r in rs if num(r, "particle precision") is not None]
                line += f" {fmt(sum(pp) / len(pp) if pp else None)} |"
            print(line)
        print()

    both = [(k, t) for k, t in (("generated", syn), ("real, full size", full), ("real, half size", half))]
    if any((s, det) in t for _, t in both for (s, _m) in t):
        print("### `egotrack track` against `egotrack detect` (F1 at IoU 0.5)\n")
        print("| sequence | set | track F1 | detect F1 | track - detect |")
        print("|---|---|---:|---:|---:|")
        worse = 0
        for name, t in both:
            for (s, m), r in sorted(t.items()):
                if m != pf or (s, det) not in t:
                    continue
                a, b = num(r, "F1"), num(t[(s, det)], "F1")
                worse += a < b
                print(f"| {s} | {name} | {a:.3f} | {b:.3f} | {a - b:+.3f} |")
        print(f"\ntrack below detect on {worse} sequences.")


if __name__ == "__main__":
    main(sys.argv[1])
