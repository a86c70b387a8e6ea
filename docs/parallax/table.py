#!/usr/bin/env python3
"""Turns the lines score.sh prints into the markdown table of docs/parallax.md: one row per
scene and the mean F1 per path and size.   score.sh ... | docs/parallax/table.py"""
import sys
from collections import defaultdict

rows, head = [], None
for line in sys.stdin:
    f = line.split()
    if not f or line.startswith('scene:'):
        continue
    if f[0] == 'path':
        head = f[3:]
        continue
    if len(f) == 3 + len(head or []):
        rows.append(f)
print('| path | size | seed | ' + ' | '.join(head) + ' |')
print('|---|---|---|' + '---|' * len(head))
for r in rows:
    print('| ' + ' | '.join(r) + ' |')
groups = defaultdict(list)
for r in rows:
    if 'n/a' in r[3:]:  # no walker to score in this scene
        continue
    groups[(r[0], r[1])].append([float(v) for v in r[3:]])
for (p, z), v in groups.items():
    means = [sum(c) / len(c) for c in zip(*v)]
    print('| **%s** | **%s** | mean of %d | ' % (p, z, len(v)) + ' | '.join('**%.3f**' % m for m in means) + ' |')
