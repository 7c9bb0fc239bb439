#!/usr/bin/env python3
"""Writes crates/torso-eval/tests/fixtures/wilcoxon.json: scipy.stats.wilcoxon on paired samples.

Run from the repository root:
    python3 -m venv .venv && .venv/bin/pip install scipy numpy
    .venv/bin/python scripts/eval/wilcoxon_fixtures.py

Data sets for n = 1..60, four kinds each: continuous (no zeros; |d| distinct by construction, but
floating-point rounding of x - y makes 11 of the 60 sets tie), ties (small integers, no zeros),
zeros (two-decimal values with about one pair in five equal), ties_zeros (Likert-like answers
1..5: zeros and ties); plus
a few hand-made sets (the paper's W = 1 and W = 6 for n = 10, all differences zero). Every data set
is run with every alternative x zero method x method (auto, exact, asymptotic); asymptotic with and
without continuity correction. Values are small integers or short decimals so that they survive
the JSON round trip bit for bit. A case scipy answers with NaN is stored with "pvalue": null.
The Rust test (crates/torso-eval/tests/wilcoxon_scipy.rs) reads the file; CI does not run Python.
"""
import json
import math
import pathlib
import warnings

import numpy as np
import scipy
from scipy import stats

OUT = pathlib.Path(__file__).resolve().parents[2] / "crates/torso-eval/tests/fixtures/wilcoxon.json"


def datasets():
    rng = np.random.default_rng(20260101)
    for n in range(1, 61):
        # continuous: distinct |d| with a shift so that both alternatives matter
        y = np.round(rng.normal(10.0, 2.0, n), 3)
        d = rng.permutation(np.arange(1, n + 1)) * 0.125 * rng.choice([-1.0, 1.0], n) + 0.05 * n
        d[d == 0] = 0.0625
        yield f"continuous_n{n}", n, "continuous", y + d, y
        # ties: integer differences from a small range, no zeros
        yi = rng.integers(1, 6, n).astype(float)
        di = rng.choice([-3.0, -2.0, -1.0, 1.0, 2.0, 3.0, 4.0], n)
        yield f"ties_n{n}", n, "ties", yi + di, yi
        # zeros: continuous with roughly one pair in five equal
        yz = np.round(rng.normal(5.0, 1.0, n), 2)
        dz = np.round(rng.normal(0.3, 1.0, n), 2)
        dz[rng.random(n) < 0.2] = 0.0
        yield f"zeros_n{n}", n, "zeros", yz + dz, yz
        # ties and zeros: Likert-like answers 1..5
        xa = rng.integers(1, 6, n).astype(float)
        ya = rng.integers(1, 6, n).astype(float)
        yield f"ties_zeros_n{n}", n, "ties_zeros", xa, ya
    # the paper: n = 10, W = 1 and W = 6 (no ties, no zeros)
    base = np.arange(1.0, 11.0)
    yield "paper_w1", 10, "paper", np.array([-1.0] + [float(k) for k in range(2, 11)]), np.zeros(10)
    yield "paper_w6", 10, "paper", np.array([-1.0, -2.0, -3.0] + [float(k) for k in range(4, 11)]), np.zeros(10)
    yield "all_zero_n5", 5, "all_zero", base[:5], base[:5]


def finite(v):
    v = float(v)
    return None if math.isnan(v) else v


def main():
    cases = []
    sets = []
    for name, n, kind, x, y in datasets():
        x = [float(v) for v in x]
        y = [float(v) for v in y]
        sets.append({"name": name, "n": n, "kind": kind, "x": x, "y": y})
        for alternative in ["two-sided", "less", "greater"]:
            for zero_method in ["wilcox", "pratt", "zsplit"]:
                for method, correction in [("auto", False), ("exact", False),
                                           ("asymptotic", False), ("asymptotic", True)]:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        res = stats.wilcoxon(x, y, zero_method=zero_method, correction=correction,
                                             alternative=alternative, method=method)
                    case = {
                        "set": name,
                        "alternative": alternative,
                        "zero_method": zero_method,
                        "method": method,
                        "correction": correction,
                        "statistic": finite(res.statistic),
                        "pvalue": finite(res.pvalue),
                    }
                    if method == "asymptotic":
                        case["zstatistic"] = finite(res.zstatistic)
                    cases.append(case)
    doc = {
        "generator": "scripts/eval/wilcoxon_fixtures.py",
        "scipy_version": scipy.__version__,
        "numpy_version": np.__version__,
        "sets": sets,
        "cases": cases,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(doc, separators=(",", ":")) + "\n")
    print(f"wrote {OUT}: {len(sets)} data sets, {len(cases)} cases, scipy {scipy.__version__}")


if __name__ == "__main__":
    main()
