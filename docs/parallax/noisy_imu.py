#!/usr/bin/env python3
"""Writes a noisy copy of an IMU log (frame,qw,qx,qy,qz,tx,ty,tz; X_cur = R X_prev + t):
per frame a rotation error of ROT deg per axis (Gaussian) plus a constant BIAS deg per axis,
and TRANS metres per axis of translation noise; the noise level of docs/epipolar.md's
"noisy IMU" (0.1 deg, 0.02 deg bias), with the translation noise at 5 % of the step.
  noisy_imu.py IN OUT [ROT] [BIAS] [TRANS] [SEED]"""
import math, random, sys

def qmul(a, b):
    w1, x1, y1, z1 = a; w2, x2, y2, z2 = b
    return (w1*w2 - x1*x2 - y1*y2 - z1*z2, w1*x2 + x1*w2 + y1*z2 - z1*y2,
            w1*y2 - x1*z2 + y1*w2 + z1*x2, w1*z2 + x1*y2 - y1*x2 + z1*w2)

def main():
    src, dst = sys.argv[1], sys.argv[2]
    rot = float(sys.argv[3]) if len(sys.argv) > 3 else 0.1
    bias = float(sys.argv[4]) if len(sys.argv) > 4 else 0.02
    trans = float(sys.argv[5]) if len(sys.argv) > 5 else 0.005
    rng = random.Random(int(sys.argv[6]) if len(sys.argv) > 6 else 7)
    lines = open(src).read().splitlines()
    out = [lines[0]]
    for line in lines[1:]:
        f = line.split(',')
        q = tuple(float(v) for v in f[1:5]); t = [float(v) for v in f[5:8]]
        e = [math.radians(bias + rot * rng.gauss(0, 1)) for _ in range(3)]
        a = math.sqrt(sum(v*v for v in e))
        s = math.sin(a / 2) / a if a > 0 else 0.5
        q = qmul((math.cos(a / 2), e[0]*s, e[1]*s, e[2]*s), q)
        t = [v + trans * rng.gauss(0, 1) for v in t]
        out.append(','.join([f[0]] + ['%.9f' % v for v in q] + ['%.9f' % v for v in t]))
    open(dst, 'w').write('\n'.join(out) + '\n')

main()
