#!/usr/bin/env python3
"""Reference values of the 95 % interval tests in src/campaign/stats.rs, computed independently
of the engine: Clopper-Pearson ends by a 40-digit bisection of the regularized incomplete beta
function (mpmath), Wilson by scipy. Usage: pip install mpmath scipy; python3 this-file."""

import mpmath as mp
from scipy.stats import binomtest

mp.mp.dps = 40


def beta_ppf(q, a, b):
    lo, hi = mp.mpf(0), mp.mpf(1)
    for _ in range(200):
        mid = (lo + hi) / 2
        if mp.betainc(a, b, 0, mid, regularized=True) < q:
            lo = mid
        else:
            hi = mid
    return lo


for k, n in [(0, 10), (1, 10), (5, 10), (0, 1000), (3, 1000), (500, 1000)]:
    w = binomtest(k, n).proportion_ci(0.95, "wilson")
    lo = 0 if k == 0 else beta_ppf(mp.mpf("0.025"), k, n - k + 1)
    hi = 1 if k == n else beta_ppf(mp.mpf("0.975"), k + 1, n - k)
    print(k, n, repr(float(w.low)), repr(float(w.high)), mp.nstr(lo, 17), mp.nstr(hi, 17))
for n in (10, 1000):
    print("zero-event 95 % upper bound", n, mp.nstr(1 - mp.mpf("0.05") ** (mp.mpf(1) / n), 17))
