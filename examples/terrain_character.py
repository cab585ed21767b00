"""The track's character: every terrain type x several seeds, adaptive gait, 3 m each.

    python examples/terrain_character.py --seeds 5 --workers 2
    python examples/terrain_character.py --seeds 10 --materials ground.toml   # on a fitted ground

Prints three Markdown tables: success rate, the CoT on three statistics (median over
runs of each run's energy per metre E / (m g d), of its peaks, the 90th percentile of its
smoothed CoT, and of its median, the non-peak level), the CoT inter-quartile range
(median over runs), mean speed, mean power, the footing (sinkage per stance, stance
slip, touch-down delay) and the loose sheet's largest displacement; the ratios the
thesis' ordering rests on, on each statistic, with a bootstrap 95 % confidence interval
over the seeds (scipy's BCa bootstrap, the terrains resampled independently, seeded);
then the energy budget (share of each term, mean over runs).
``--figure`` draws the budget per terrain.
"""

from __future__ import annotations

import argparse
import json
import os
from concurrent.futures import ProcessPoolExecutor

import sim  # noqa: F401  first: it pins numpy's arithmetic (BLAS kernels, SIMD loops) before numpy loads
import numpy as np

# the CoT's statistics of a walk: what a planner pays, the peaks, the non-peak level
STATISTICS = {"cot_energy_per_m": "energy per metre", "cot_p90": "peaks (90th pct)", "cot_median": "median"}
# the ratios the thesis' ordering rests on: (numerator, denominator), on every statistic, and the speed on fabric
PAIRS = (("black", "flat"), ("black_rough", "blocks"), ("black_rough", "flat"), ("blocks", "flat"), ("grass", "flat"),
         ("grass_rough", "flat"))
RATIOS = tuple((top, bottom, figure) for top, bottom in PAIRS for figure in STATISTICS) + (
    ("black", "flat", "mean_speed_m_s"),)


def _one(job: tuple) -> dict:
    from cotbench.cli.summary import walk_summary
    from sim.episode import WalkConfig, walk

    terrain, seed, length, materials = job
    return walk_summary(walk(WalkConfig(terrain=terrain, distance_m=length, seed=seed, materials=materials)))


def main() -> None:
    from sim.energy import TERMS
    from sim.terrain import TERRAIN_TYPES
    from sim.terrain.materials import MaterialsError, as_materials

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--length", type=float, default=3.0, help="segment length, m")
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--json", help="also write every run's summary to this file")
    parser.add_argument("--figure", help="draw the energy budget per terrain to this PNG")
    parser.add_argument("--materials", help="a materials file (TOML) for the ground (default: the built-in)")
    args = parser.parse_args()
    try:
        materials = as_materials(args.materials)
    except MaterialsError as exc:
        raise SystemExit(f"terrain_character: {exc}") from None
    jobs = [(t, s, args.length, materials) for t in TERRAIN_TYPES for s in range(args.seeds)]
    with ProcessPoolExecutor(args.workers) as pool:
        runs = list(pool.map(_one, jobs))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(runs, f, indent=1)
    print("| terrain | success | CoT: energy per metre | CoT: peaks (90th pct) | CoT: median | CoT IQR | "
          "mean speed (m/s) | mean power (W) | sinkage (mm) | stance slip (mm) | touch-down delay (s) | "
          "sheet moved (mm, max) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for t in TERRAIN_TYPES:
        rs = [r for r in runs if r["terrain"] == t]
        ok = np.mean([r["status"] == "ok" for r in rs])
        cot = " | ".join(f"{np.median([r[k] for r in rs if r[k] is not None]):.1f}" for k in STATISTICS)
        iqr = np.median([r["cot_iqr"] for r in rs])
        speed = np.mean([r["mean_speed_m_s"] for r in rs])
        power = np.mean([r["mean_power_w"] for r in rs])
        foot = {k: np.nanmean([np.nan if r["footing"][k] is None else r["footing"][k] for r in rs])
                for k in ("sinkage_per_stance_mm", "stance_slip_mm", "touchdown_delay_s")}
        peaks = [r["sheet_peak_mm"] for r in rs if r["sheet_peak_mm"] is not None]
        sheet = f"{max(peaks):.1f}" if peaks else "-"
        print(f"| {t} | {ok:.0%} ({sum(r['status'] == 'ok' for r in rs)}/{len(rs)}) | {cot} | {iqr:.1f} | "
              f"{speed:.4f} | {power:.1f} | {foot['sinkage_per_stance_mm']:.1f} | {foot['stance_slip_mm']:.1f} | "
              f"{foot['touchdown_delay_s']:.3f} | {sheet} |")
    print()
    print("| ratio | figure | median ratio | bootstrap 95 % CI |")
    print("|---|---|---|---|")
    for top, bottom, figure in RATIOS:
        ratio, (low, high) = _ratio_ci(runs, top, bottom, figure)
        print(f"| {top} / {bottom} | {STATISTICS.get(figure, 'speed')} | {ratio:.3f} | [{low:.3f}, {high:.3f}] |")
    shares = {t: {k: np.mean([r["energy_budget"][f"{k}_share"] for r in runs if r["terrain"] == t]) for k in TERMS}
              for t in TERRAIN_TYPES}
    print()
    print("| terrain | " + " | ".join(TERMS) + " |")
    print("|---|" + "---|" * len(TERMS))
    for t in TERRAIN_TYPES:
        print(f"| {t} | " + " | ".join(f"{100 * shares[t][k]:.1f} %" for k in TERMS) + " |")
    if args.figure:
        _draw_budget(shares, args.figure)


def _ratio_ci(runs: list[dict], top: str, bottom: str, figure: str) -> tuple[float, tuple[float, float]]:
    """The ratio of two terrains' medians over runs of ``figure``, and its bootstrap 95 % CI."""
    from scipy.stats import bootstrap

    def values(terrain: str) -> np.ndarray:
        return np.array([r[figure] for r in runs if r["terrain"] == terrain and r[figure] is not None])

    def ratio(a: np.ndarray, b: np.ndarray, axis: int = -1) -> np.ndarray:
        return np.median(a, axis=axis) / np.median(b, axis=axis)

    a, b = values(top), values(bottom)
    ci = bootstrap((a, b), ratio, n_resamples=9999, method="BCa", rng=np.random.default_rng(0)
                   ).confidence_interval
    return float(ratio(a, b)), (float(ci.low), float(ci.high))


def _draw_budget(shares: dict[str, dict[str, float]], path: str) -> None:
    import matplotlib

    from sim.energy import TERMS

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4))
    left = np.zeros(len(shares))
    for term in TERMS:
        width = np.array([100 * shares[t][term] for t in shares])
        ax.barh(list(shares), width, left=left, label=term)
        left += width
    ax.set_xlabel("share of battery energy (%)")
    ax.invert_yaxis()
    ax.legend(ncol=len(TERMS), loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
