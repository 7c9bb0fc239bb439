#!/usr/bin/env python3
"""The coupling model of `torso sim stiffness` (crates/torso-sim, SPEC §4) with
scipy.integrate.solve_ivp, for a side-by-side timing against the Rust integrator.

Same model, profile and A_aa definition as the Rust default: the Appendix equations with the
corrected controller sign (F_c = -k_s l sin(theta)), the staged force 0, 1/5, ..., 1, ..., 0 of
h_m = 33.65 N for 10 s each, each stage integrated on its own, A_aa = mean |theta_ddot| over a
uniform 1 kHz grid on [0, 110) s. Default method DOP853 with rtol 1e-8, atol 1e-10 (the Rust
default tolerances). Benchmark only; not run in CI.

    .venv/bin/python scripts/sim/coupling_scipy.py [--ks 2000] [--method DOP853] [--repeat 5]
"""

import argparse
import math
import time

import numpy as np
from scipy.integrate import solve_ivp

M_PEND, M_CART, L, G = 32.7, 75.0, 0.25, 10.0
KC, KD, K2, K3, HM = 30.0, 1.0, 0.02, 100.0, 33.65
LEVELS = [0, 0.2, 0.4, 0.6, 0.8, 1.0, 0.8, 0.6, 0.4, 0.2, 0]
STAGE_S = 10.0


def rhs(ks, h):
    def f(_t, y):
        _, xd, th, thd = y
        s, c = math.sin(th), math.cos(th)
        u = K3 * (K2 * (-ks * L * s) - xd)
        den = M_CART + M_PEND * s * s
        xdd = (M_PEND * G * s * c - ks * L * s * c * c - M_PEND * L * thd * thd * s
               - KC * L * c * c * thd + h * c + u - KD * xd) / den
        thdd = (xdd * c + G * s) / L - (ks * s * c + KC * c * thd) / M_PEND + h / (M_PEND * L)
        return [xd, xdd, thd, thdd]
    return f


def theta_ddot(ks, h, y):
    """thetaddot of the same model, vectorised over the columns of y."""
    _, xd, th, thd = y
    s, c = np.sin(th), np.cos(th)
    u = K3 * (K2 * (-ks * L * s) - xd)
    den = M_CART + M_PEND * s * s
    xdd = (M_PEND * G * s * c - ks * L * s * c * c - M_PEND * L * thd * thd * s
           - KC * L * c * c * thd + h * c + u - KD * xd) / den
    return (xdd * c + G * s) / L - (ks * s * c + KC * c * thd) / M_PEND + h / (M_PEND * L)


def run(ks, method, rtol, atol, sample_hz=1000.0):
    y = np.zeros(4)
    total = 0.0
    count = 0
    evals = 0
    n_per_stage = int(round(STAGE_S * sample_hz))
    for k, level in enumerate(LEVELS):
        t0, t1 = k * STAGE_S, (k + 1) * STAGE_S
        h = level * HM
        sol = solve_ivp(rhs(ks, h), (t0, t1), y, method=method, rtol=rtol, atol=atol,
                        dense_output=True)
        if not sol.success:
            raise RuntimeError(sol.message)
        evals += sol.nfev
        grid = t0 + np.arange(n_per_stage) / sample_hz
        total += np.abs(theta_ddot(ks, h, sol.sol(grid))).sum()
        count += len(grid)
        y = sol.y[:, -1]
    return total / count, count, evals


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ks", type=float, action="append")
    p.add_argument("--method", default="DOP853")
    p.add_argument("--rtol", type=float, default=1e-8)
    p.add_argument("--atol", type=float, default=1e-10)
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args()
    for ks in a.ks or [2000.0, 3000.0]:
        times = []
        for _ in range(a.repeat):
            start = time.perf_counter()
            aa, n, evals = run(ks, a.method, a.rtol, a.atol)
            times.append(time.perf_counter() - start)
        print(f"k_s {ks:g} N/m: A_aa = {aa:.6f} rad/s^2 = {math.degrees(aa):.4f} deg/s^2 "
              f"over {n} samples; {a.method} rtol {a.rtol:g}: "
              f"median {sorted(times)[len(times) // 2] * 1e3:.1f} ms per 110 s run "
              f"(best {min(times) * 1e3:.1f} ms, {evals} RHS evaluations)")


if __name__ == "__main__":
    main()
