#!/usr/bin/env python3
"""Writes the example frame streams in examples/streams/ (standard library only).

A synthetic rider on the default device (5 FSRs, 5 V supply, 10 kOhm dividers, bar IMU bending
about y, base IMU level), sampled at 100 Hz:

- calibrate-then-drive.csv: neutral calibration (long press), direction calibration (double press,
  the 11 holds), then the rider arms in the dead zone, drives forward, arcs left, spins right,
  backs up and leans back (no contact).
- faults.csv: with the example profile, drives and then shows SAF-2 (over-bend), SAF-8 (reset), SAF-7
  (e-stop during a turn), SAF-4 (bar IMU stream stops), SAF-10 (timestamps going backwards).

Run:  python3 scripts/replay/make_example_streams.py
"""
import math
import os

DT = 0.01
VS, RM = 5.0, 10_000.0
HEADER = ("t,fsr1,fsr2,fsr3,fsr4,fsr5,bar_qw,bar_qx,bar_qy,bar_qz,"
          "base_qw,base_qx,base_qy,base_qz,button,estop,reset")
FORWARD = [1.0, 10.0, 60.0, 10.0, 1.0]
LEFT = [1.0, 1.0, 15.0, 60.0, 10.0]
SPIN_RIGHT = [60.0, 20.0, 1.0, 1.0, 1.0]
RELAXED = [1.0] * 5
NONE = [0.0] * 5
POSTURES = [
    [60.0, 20.0, 1.0, 1.0, 1.0],
    [20.0, 60.0, 10.0, 1.0, 1.0],
    [1.0, 10.0, 60.0, 10.0, 1.0],
    [1.0, 1.0, 10.0, 60.0, 20.0],
    [1.0, 1.0, 1.0, 20.0, 60.0],
]
BEND = [15.0, 20.0, 25.0, 20.0, 15.0]
SCHEDULE = [0, 1, 2, 3, 4, 3, 2, 1, 0, 1, 2]


def volts(g_us):
    rg = RM * g_us * 1e-6
    return VS * rg / (rg + 1.0)


class Stream:
    def __init__(self):
        self.rows = [HEADER]
        self.t = 0.0
        self.theta = 0.0

    def step(self, theta, lam, button=0, estop=0, reset=0, bar=True, t=None):
        self.theta += max(-0.8, min(0.8, theta - self.theta))  # rider moves at most 80 deg/s
        if t is None:
            self.t += DT
            t = self.t
        fsr = ",".join(f"{volts(g):.6f}" for g in lam)
        h = math.radians(self.theta) / 2
        q = f"{math.cos(h):.9f},0,{math.sin(h):.9f},0" if bar else ",,,"
        self.rows.append(f"{t:.2f},{fsr},{q},1,0,0,0,{button},{estop},{reset}")

    def hold(self, secs, theta, lam, **kw):
        for _ in range(round(secs / DT)):
            self.step(theta, lam, **kw)

    def write(self, path):
        with open(path, "w") as f:
            f.write("\n".join(self.rows) + "\n")


def calibrate_then_drive():
    s = Stream()
    s.hold(0.5, 0, RELAXED)
    s.hold(0.6, 0, RELAXED, button=1)       # long press: neutral calibration
    s.hold(2.5, 0, RELAXED)                 # relax for 2 s
    s.hold(0.1, 0, RELAXED, button=1)       # double press: direction calibration
    s.hold(0.1, 0, RELAXED)
    s.hold(0.1, 0, RELAXED, button=1)
    s.hold(2.04, 0, RELAXED)                # lead-in
    for j in SCHEDULE:
        s.hold(3.0, BEND[j], POSTURES[j])
    s.hold(1.5, 0, RELAXED)                 # arm (SAF-1) in the dead zone
    s.hold(4.0, 22, FORWARD)
    s.hold(3.0, 18, LEFT)
    s.hold(2.0, 0, FORWARD)
    s.hold(3.0, 15, SPIN_RIGHT)
    s.hold(2.0, 0, FORWARD)
    s.hold(3.0, -10, FORWARD)               # backwards
    s.hold(2.0, 0, FORWARD)
    s.hold(2.0, 20, FORWARD)
    s.hold(2.0, 20, NONE)                   # leans back: no contact (SAF-6)
    return s


def faults():
    s = Stream()
    s.hold(1.2, 0, FORWARD)                 # arm
    s.hold(3.0, 30, FORWARD)
    s.hold(1.0, 45, FORWARD)                # over-bend: controlled stop (SAF-2)
    s.hold(1.0, 0, FORWARD)                 # back to the dead zone: armed again
    s.hold(3.0, 30, LEFT)
    s.hold(0.2, 30, LEFT, estop=1)          # e-stop during a turn (SAF-7)
    s.hold(0.5, 0, FORWARD)
    s.hold(0.05, 0, FORWARD, reset=1)       # reset once released (SAF-8)
    s.hold(1.5, 0, FORWARD)
    s.hold(2.0, 25, FORWARD)
    s.hold(0.5, 25, FORWARD, bar=False)     # bar IMU stream stops (SAF-4)
    s.hold(0.5, 0, FORWARD)
    s.hold(0.05, 0, FORWARD, reset=1)
    s.hold(1.5, 0, FORWARD)
    s.hold(1.0, 25, FORWARD)
    t = s.t
    for _ in range(3):                      # timestamps going backwards (SAF-10, then SAF-4)
        s.step(25, FORWARD, t=t - 0.5)
    s.hold(0.5, 25, FORWARD)
    return s


if __name__ == "__main__":
    out = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "streams")
    os.makedirs(out, exist_ok=True)
    calibrate_then_drive().write(os.path.join(out, "calibrate-then-drive.csv"))
    faults().write(os.path.join(out, "faults.csv"))
