"""The ground's sensitivity study as tables and a figure (``examples/ground_sensitivity.py`` runs it).

A study (``morris.json``, ``kind: morris``) holds per terrain ratio and statistic the
Morris measures of every ground parameter: mu* (the mean absolute elementary effect, in
the ratio's units per step of two thirds of the parameter's range at 4 levels), sigma
(their spread: interaction or non-linearity), the ratio at the default ground, and the
mu* that the walks' own noise gives alone (``noise_floor``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

RATIOS = (("black", "flat"), ("black_rough", "blocks"), ("grass", "flat"), ("grass_rough", "flat"),
          ("blocks", "flat"))  # the thesis' ordering rests on these, on every statistic
# the table's columns: the statistic each of the thesis' sentences names (peaks for the fabric, the median for
# the rest: "within 0.85-1.15 of flat"), and the speed on fabric
SHOWN = (("black", "flat", "cot_p90"), ("black_rough", "blocks", "cot_p90"), ("black_rough", "blocks", "cot_median"),
         ("grass", "flat", "cot_median"), ("grass_rough", "flat", "cot_median"), ("blocks", "flat", "cot_median"),
         ("black", "flat", "mean_speed_m_s"))


def markdown(study: dict) -> str:
    """mu* (sigma) per parameter for the ratios of ``SHOWN``, and each ratio's baseline."""
    cols = [f"{a}/{b} {f}" for a, b, f in SHOWN]
    heads = [f"{c.split()[0]} {'speed' if 'speed' in c else c.split('_')[-1]}" for c in cols]
    lines = ["| parameter | " + " | ".join(heads) + " |", "|---" * (len(cols) + 1) + "|",
             "| *ratio at the default* | " + " | ".join(f"{study['ratios'][c]['baseline']:.3f}" for c in cols) + " |",
             "| *mu\\* of noise alone* | "
             + " | ".join(f"{study['ratios'][c]['noise_floor']:.3f}" for c in cols) + " |"]
    for i, name in enumerate(study["parameters"]):
        cells = [study["ratios"][c] for c in cols]
        lines.append(f"| {name} | " + " | ".join(f"{r['mu_star'][i]:.3f} ({r['sigma'][i]:.3f})" for r in cells) + " |")
    return "\n".join(lines)


def figure(study: dict, path: str) -> None:
    """mu* against sigma per ratio of ``SHOWN``, the noise floor dashed, to the PNG ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 4, figsize=(16, 7.5))
    for ax, (a, b, f) in zip(axes.flat, SHOWN):
        r = study["ratios"][f"{a}/{b} {f}"]
        ax.scatter(r["mu_star"], r["sigma"], s=12)
        ax.axvline(r["noise_floor"], color="grey", lw=0.8, ls="--")
        for i in [i for i in np.argsort(r["mu_star"])[-4:] if r["mu_star"][i] > 0]:  # the four that matter most
            ax.annotate(study["parameters"][i], (r["mu_star"][i], r["sigma"][i]), fontsize=7)
        ax.set_title(f"{a} / {b}: {'speed' if 'speed' in f else f}", fontsize=9)
        ax.set_xlabel("mu*")
        ax.set_ylabel("sigma")
    axes.flat[-1].axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def markdown_blocks(study: dict[str, Any]) -> dict[str, str]:
    """The README's table of a study, by block name."""
    return {"morris": markdown(study)}
