#!/usr/bin/env python3
"""Writes swing_with_reference.csv: one IMU at the pivot of a swinging body, with the exact
orientation an optical system would give as the reference (python3 standard library only).

Motion: 1 s still, then 20 s of a smooth swing about an axis tilted out of the horizontal plane,
with a slower sway about the vertical and a twist of the sensor about its own x axis (so the
reference turns about all three axes, as the conformance check
reference_quaternions_follow_gyroscope needs to tell a wrong quaternion order from the right one). The swing
amplitude ramps in and out smoothly (no jump in rate). At 100 Hz:
  time_ms, ax ay az (g: gravity in the sensor frame; the sensor sits at the pivot, so there is no
  other acceleration), gx gy gz (deg/s: body rate in the sensor frame), qw qx qy qz (sensor frame to
  the optical world frame, scalar first). The gyroscope and accelerometer carry small deterministic
  noise (a fixed seed) and a small constant gyroscope bias; the reference is exact.

Run: python3 make_swing.py [OUT.csv]   (default: swing_with_reference.csv beside this script)
"""
import math
import os
import random
import sys

RATE_HZ = 100.0
STILL_S = 1.0
SWING_S = 20.0
RAMP_S = 2.0  # amplitude ramps over the first and last RAMP_S of the swing

# Swing: 50 deg about a horizontal axis tilted 25 deg up, period 1.6 s.
# Sway: 40 deg about the world vertical, period 2.9 s.
# Twist: 35 deg about the sensor's own x axis, period 2.3 s.
SWING_AMP = math.radians(50.0)
SWING_W = 2.0 * math.pi / 1.6
SWAY_AMP = math.radians(40.0)
SWAY_W = 2.0 * math.pi / 2.9
TWIST_AMP = math.radians(35.0)
TWIST_W = 2.0 * math.pi / 2.3
TILT = math.radians(25.0)

GYRO_NOISE_DPS = 0.15
GYRO_BIAS_DPS = (0.2, -0.1, 0.05)
ACC_NOISE_G = 0.002
SEED = 16


def qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def qconj(q):
    return (q[0], -q[1], -q[2], -q[3])


def qaxis(axis, angle):
    s = math.sin(0.5 * angle)
    return (math.cos(0.5 * angle), axis[0] * s, axis[1] * s, axis[2] * s)


def rotate(q, v):
    """v expressed after rotation by q: q * (0, v) * q^-1."""
    r = qmul(qmul(q, (0.0, v[0], v[1], v[2])), qconj(q))
    return r[1:]


def envelope(t):
    """Smooth 0..1 amplitude envelope and its time derivative (zero while still)."""
    s = t - STILL_S
    if s <= 0.0 or s >= SWING_S:
        return 0.0, 0.0
    if s < RAMP_S:
        x = s / RAMP_S
    elif s > SWING_S - RAMP_S:
        x = (SWING_S - s) / RAMP_S
    else:
        return 1.0, 0.0
    sign = 1.0 if s < RAMP_S else -1.0
    e = 0.5 - 0.5 * math.cos(math.pi * x)
    de = 0.5 * math.pi * math.sin(math.pi * x) / RAMP_S * sign
    return e, de


# Fixed parts: the swing axis (world frame) and the sensor's mounting at rest (sensor -> world).
SWING_AXIS = (0.0, math.cos(TILT), math.sin(TILT))
SWAY_AXIS = (0.0, 0.0, 1.0)
Q_MOUNT = qmul(qaxis((1.0, 0.0, 0.0), math.radians(10.0)), qaxis((0.0, 0.0, 1.0), math.radians(30.0)))


def state(t):
    """Reference orientation q (sensor -> world) and body rate (sensor frame, rad/s) at t."""
    e, de = envelope(t)
    s = t - STILL_S
    swing = SWING_AMP * e * math.sin(SWING_W * s)
    dswing = SWING_AMP * (de * math.sin(SWING_W * s) + e * SWING_W * math.cos(SWING_W * s))
    sway = SWAY_AMP * e * math.sin(SWAY_W * s)
    dsway = SWAY_AMP * (de * math.sin(SWAY_W * s) + e * SWAY_W * math.cos(SWAY_W * s))
    twist = TWIST_AMP * e * math.sin(TWIST_W * s)
    dtwist = TWIST_AMP * (de * math.sin(TWIST_W * s) + e * TWIST_W * math.cos(TWIST_W * s))
    # q = A(sway about world z) * B(swing about the tilted world axis) * mount * C(twist, body x).
    a = qaxis(SWAY_AXIS, sway)
    b = qaxis(SWING_AXIS, swing)
    c = qaxis((1.0, 0.0, 0.0), twist)
    p = qmul(qmul(a, b), Q_MOUNT)
    q = qmul(p, c)
    # World rate of p: sway axis * dsway + (A applied to the swing axis) * dswing; in the sensor
    # frame that is C^-1 p^-1 w, plus the twist rate about the sensor's x axis.
    swing_world = rotate(a, SWING_AXIS)
    w_world = tuple(SWAY_AXIS[i] * dsway + swing_world[i] * dswing for i in range(3))
    w_body = rotate(qconj(q), w_world)
    w_body = (w_body[0] + dtwist, w_body[1], w_body[2])
    return q, w_body


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "swing_with_reference.csv")
    rng = random.Random(SEED)
    n = int(round((STILL_S + SWING_S + STILL_S) * RATE_HZ))
    lines = ["time_ms,ax,ay,az,gx,gy,gz,qw,qx,qy,qz"]
    for k in range(n):
        t = k / RATE_HZ
        q, w = state(t)
        if q[0] < 0.0:
            q = tuple(-c for c in q)
        up = rotate(qconj(q), (0.0, 0.0, 1.0))  # specific force at rest: +1 g along world up
        acc = [up[i] + rng.gauss(0.0, ACC_NOISE_G) for i in range(3)]
        gyr = [math.degrees(w[i]) + GYRO_BIAS_DPS[i] + rng.gauss(0.0, GYRO_NOISE_DPS)
               for i in range(3)]
        lines.append("%d,%.5f,%.5f,%.5f,%.4f,%.4f,%.4f,%.7f,%.7f,%.7f,%.7f" %
                     ((round(t * 1000.0),) + tuple(acc) + tuple(gyr) + tuple(q)))
    with open(out + ".tmp", "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(out + ".tmp", out)


if __name__ == "__main__":
    main()
