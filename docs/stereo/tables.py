#!/usr/bin/env python3
"""Markdown tables of docs/stereo.md from compare.sh's output: its stdout (DETECTIONS file) and
the stereo_eval.json of each scene under OUT.   docs/stereo/tables.py OUT DETECTIONS"""
import json, pathlib, statistics, sys

out, detections = pathlib.Path(sys.argv[1]), sys.argv[2]
rows = [l.split() for l in open(detections) if l.split() and l.split()[0] in ("forward", "turning", "lateral")]
paths = ["forward", "turning", "lateral"]
print("| path | scenes | mono P | mono R | stereo tracks P | stereo tracks R | seed 002 boxes P | seed 002 boxes R |")
print("|---|---|---|---|---|---|---|---|")
for p in paths + ["all"]:
    rs = [r for r in rows if p == "all" or r[0] == p]
    if not rs: continue
    m = [statistics.mean(float(r[i]) for r in rs) for i in range(2, 8)]
    print(f"| {p} | {len(rs)} | " + " | ".join(f"{v:.3f}" for v in m) + " |")
print()
print("| path | disparity MAE px | bad > 1 px | density | flow EPE mean / median px | frames ok | |dV|/|V| median / mean / max | |dW| median deg/frame | |dW|/|W| median | ego-flow error median / max | evidence objects / background | lit objects / background |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for p in paths:
    js = [json.load(open(f)) for f in sorted(out.glob(f"{p}-*/stereo_eval.json"))]
    if not js: continue
    mean = lambda f: statistics.mean(f(j) for j in js)
    ok = sum(j["odometry"]["ok"] for j in js); steps = sum(j["odometry"]["steps"] for j in js)
    o = lambda k, s: [j["odometry"][k][s] for j in js if j["odometry"][k]["n"] > 0]
    print(f"| {p} | {mean(lambda j: j['disparity']['mean_abs']):.3f} | {100*mean(lambda j: j['disparity']['bad1']):.1f} % "
          f"| {100*mean(lambda j: j['disparity']['density']):.1f} % "
          f"| {mean(lambda j: j['flow']['epe_mean']):.2f} / {mean(lambda j: j['flow']['epe_median']):.2f} | {ok}/{steps} "
          f"| {100*statistics.median(o('translation_error','median')):.2f} / {100*statistics.mean(o('translation_error','mean')):.2f} / {100*max(o('translation_error','max')):.2f} % "
          f"| {statistics.median(o('rotation_error_deg','median')):.4f} "
          f"| {(100*statistics.median(o('rotation_error','median'))) if o('rotation_error','median') else float('nan'):.2f} % "
          f"| {100*statistics.median(o('ego_flow_error','median')):.2f} / {100*max(o('ego_flow_error','max')):.2f} % "
          f"| {mean(lambda j: j['evidence']['mean_objects']):.3f} / {mean(lambda j: j['evidence']['mean_background']):.4f} "
          f"| {100*mean(lambda j: j['evidence']['lit_objects']):.1f} / {100*mean(lambda j: j['evidence']['lit_background']):.1f} % |")
print()
print("| path | ms disparity | flow | odometry | residual | segmentation | total | frames/s |")
print("|---|---|---|---|---|---|---|---|")
for p in paths:
    js = [json.load(open(f)) for f in sorted(out.glob(f"{p}-*/stereo_eval.json"))]
    if not js: continue
    ms = {k: statistics.median(j["ms"][k] for j in js) for k in ["disparity","flow","odometry","residual","segmentation","total"]}
    print(f"| {p} | " + " | ".join(f"{ms[k]:.1f}" for k in ["disparity","flow","odometry","residual","segmentation","total"]) + f" | {1000/ms['total']:.1f} |")
