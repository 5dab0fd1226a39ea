"""The comfort and safety tables: ``python3 benches/comfort_safety_tables.py``.

Prints, as Markdown tables:

* the comfort and safety table of the paper's base case (:func:`pemtrack.assess.comfort_safety_rows`)
  at 200 and 350 km/h, by PEM;
* PEM against Monte Carlo for each assessment on the reduced test case (200 frequencies, 2000
  samples, seed 7: the case and ensemble of the slow tests in ``tests/test_assess.py``), with
  the Monte Carlo standard errors.

About a minute on two cores.
"""

from __future__ import annotations

import math
import warnings

import numpy as np


def main() -> None:
    import pemtrack as pt
    from pemtrack import assess
    from pemtrack.testing import reduced_case

    warnings.simplefilter("ignore")  # the band's longest wavelengths beyond the spectrum's
    outs = ["car_body_acceleration", "car_body_pitch_acceleration", *(f"wheel_rail_force_{j}" for j in range(1, 5))]
    tables = {}
    for v in (200.0, 350.0):
        res = pt.pem(pt.Case.paper().replace("analysis.speed_kmh", v), outputs=outs)
        tables[v] = assess.comfort_safety_rows(res)
    print("| quantity | 200 km/h | 350 km/h |\n|---|---|---|")
    for a, b in zip(tables[200.0], tables[350.0], strict=True):
        print(f"| {a['quantity']} ({a['unit']}) | {a['value']:.4g} | {b['value']:.4g} |")

    case = reduced_case(n_freq=200)
    names = ["wheel_rail_force_1", "car_body_acceleration", "car_body_pitch_acceleration", "rail_displacement"]
    n = 2000
    res = pt.pem(case, outputs=names)
    mc = pt.monte_carlo(case, n, seed=7, outputs=names, keep=names)
    w = res.window
    floor, force = assess.floor_point(8.75), "wheel_rail_force_1"
    print("\n| quantity | PEM | Monte Carlo |\n|---|---|---|")
    for wn in ("Wk", "Wb", "Wb_en12299"):
        p, m = assess.weighted_rms(res, floor, wn, method="time"), assess.weighted_rms(mc, floor, wn)
        print(f"| {wn} RMS, window, floor @ +8.75 m (m/s², time filter) | {p.window:.4f} | "
              f"{m.window:.4f} ± {m.sampling_error:.4f} |")  # fmt: skip
    p, m = assess.sperling(res, floor, method="time"), assess.sperling(mc, floor)
    print(f"| Wz, window | {p.window:.3f} | {m.window:.3f} ± {m.sampling_error:.3f} |")
    ep, em = assess.en12299_vertical(res, floor), assess.en12299_vertical(mc, floor)
    print(f"| EN 12299 6·a (short window: {ep.short}) | {ep.value:.4f} | {em.value:.4f} (P95 over the samples) |")
    lp, lm = assess.spectral_moments(res, force), assess.spectral_moments(mc, force)
    for k in ("lambda0", "lambda1", "lambda2"):
        print(f"| {k} of P1, window mean | {lp[k][w].mean():.4g} | {lm[k][w].mean():.4g} |")
    gp = assess.coherence(res, force, "rail_displacement", method="fourier")
    gm = assess.coherence(mc, force, "rail_displacement")
    se = math.sqrt(2) * np.sqrt(gp) * (1 - gp) / math.sqrt(n)
    print(
        f"| coherence P1 / rail displacement: max \\|z\\| over the frequencies | | {np.abs((gm - gp) / se).max():.2f} |"
    )
    sigma = float(assess.sd(res, force)[w].mean())
    for r in (2.0, 3.0, 4.0):
        b = r * sigma
        pv = float(assess.exceedance_probability(res, force, b))
        pp = float(assess.exceedance_probability(res, force, b, method="poisson"))
        pm = float(assess.exceedance_probability(mc, force, b))
        e = math.sqrt(max(pm * (1 - pm), 1e-4) / n)
        print(f"| P(\\|P1\\| > {r:g}σ), Vanmarcke / Poisson | {pv:.4f} / {pp:.4f} | {pm:.4f} ± {e:.4f} |")
    xp, xm = assess.expected_maximum(res, force), assess.expected_maximum(mc, force)
    print(f"| E[max \\|P1\\|] (kN) | {xp.expected / 1e3:.2f} | {xm.expected / 1e3:.2f} |")
    for ratio in (0.3, 0.4):
        print(f"| unloading {ratio:g} | {assess.wheel_unloading(res, 1, ratio):.4f} | "
              f"{assess.wheel_unloading(mc, 1, ratio):.4f} |")  # fmt: skip


if __name__ == "__main__":
    main()
