"""Tables (Markdown) and figures (PNG) from saved benchmark results; ``REPORT.md``.

Everything here reads only the files a benchmark wrote (``results.csv``,
``predictions.csv``, ``scenario.json``), so ``cotbench report R`` rebuilds it all.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cotbench.experiments import replicates  # noqa: E402
from cotbench.versions import LOCK, drift_line  # noqa: E402
from cotbench.experiments.learners import label as learner_label  # noqa: E402
from cotbench.plugins import file_name  # noqa: E402
from sim.terrain import terrain_type  # noqa: E402

PLOT_TOP_PER_TRUTH = 1.5  # trajectory figures: the CoT axis ends at 1.5 x the highest true CoT


def _results(out: Path) -> list[dict]:
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in ("mean_abs_error", "var_abs_error", "wall_s"):
            r[k] = float(r[k])
    return rows


def table(rows: list[dict]) -> str:
    """The thesis' table shape: Learning | Feature | Mean | Var, best row in bold."""
    finite = [r for r in rows if np.isfinite(r["mean_abs_error"])]
    best = min(finite, key=lambda r: r["mean_abs_error"]) if finite else None
    lines = ["| Learning | Feature | Mean | Var | pairs (learn / infer) |", "|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["learner"], r["feature"])):
        cells = [learner_label(r["learner"]), r["feature"], f"{r['mean_abs_error']:.3f}", f"{r['var_abs_error']:.3f}"]
        if r is best:
            cells = [f"**{c}**" for c in cells]
        lines.append("| " + " | ".join(cells) + f" | {r['n_learn']} / {r['n_infer']} |")
    return "\n".join(lines)


def _predictions(out: Path) -> dict[tuple[str, str], dict[str, np.ndarray]]:
    """Each cell's truth, prediction (NaN where none), phase and terrain by pair, from
    ``predictions.csv`` (read by column position: a dictionary per row costs most of it)."""
    series: dict[tuple[str, str], dict[str, list]] = {}
    with open(out / "predictions.csv") as f:
        rows = csv.reader(f)
        header = next(rows)
        learner, feature, truth, pred, phase, terrain = (header.index(n) for n in (
            "learner", "feature", "truth_cot", "predicted_cot", "phase", "terrain"))
        for row in rows:
            s = series.setdefault((row[learner], row[feature]), {k: [] for k in ("truth", "pred", "phase", "terrain")})
            s["truth"].append(float(row[truth]))
            s["pred"].append(float(row[pred]) if row[pred] else np.nan)
            s["phase"].append(row[phase])
            s["terrain"].append(row[terrain])
    return {k: {n: np.asarray(v) for n, v in s.items()} for k, s in series.items()}


def _terrain_colour(ref: str) -> str:
    try:
        return terrain_type(ref).colour
    except ValueError:  # "none" (off every patch), or a plug-in terrain this installation lacks
        return "#ffffff"


def _trajectory_figure(path: Path, title: str, curves: dict[str, np.ndarray], truth: np.ndarray,
                       terrain: np.ndarray, phase: np.ndarray) -> None:
    fig, ax = plt.subplots(figsize=(11, 3.6))
    x = np.arange(len(truth))
    start = 0
    for i in range(1, len(terrain) + 1):  # shade runs of the same terrain
        if i == len(terrain) or terrain[i] != terrain[start]:
            ax.axvspan(start, i, color=_terrain_colour(str(terrain[start])), alpha=0.25, lw=0)
            ax.text((start + i) / 2, 1.0, str(terrain[start]), transform=ax.get_xaxis_transform(), ha="center",
                    va="bottom", fontsize=7)
            start = i
    infer = np.flatnonzero(phase == "infer")
    if infer.size:
        ax.axvline(infer[0], color="k", ls="--", lw=1)
    ax.plot(x, truth, color="k", lw=1.2, label="CoT ground truth")
    for label, pred in curves.items():
        ax.plot(x, pred, lw=0.9, label=label)
    top = PLOT_TOP_PER_TRUTH * float(np.nanmax(truth))  # CoT is positive: the axes follow the truth
    ax.set_ylim(0.0, top)
    off = sum(int(np.sum((p < 0) | (p > top))) for p in curves.values())
    ax.set_xlabel("pair (in the order the robot met them); dashed: learning | inference"
                  + (f"; {off} prediction{'s' * (off != 1)} off the axes" if off else ""))
    ax.set_ylabel("CoT")
    ax.set_title(title, fontsize=9, pad=14)
    ax.legend(fontsize=7, ncols=3, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _heatmap(path: Path, rows: list[dict], title: str) -> None:
    learners = sorted({r["learner"] for r in rows})
    feats = sorted({r["feature"] for r in rows})
    grid = np.full((len(learners), len(feats)), np.nan)
    for r in rows:
        grid[learners.index(r["learner"]), feats.index(r["feature"])] = r["mean_abs_error"]
    fig, ax = plt.subplots(figsize=(1.0 + 0.75 * len(feats), 1.2 + 0.45 * len(learners)))
    im = ax.imshow(grid, cmap="viridis_r", aspect="auto")
    ax.set_xticks(range(len(feats)), feats, rotation=45, ha="right", fontsize=7)
    ax.set_yticks(range(len(learners)), [learner_label(n) for n in learners], fontsize=8)
    for i in range(len(learners)):
        for j in range(len(feats)):
            if np.isfinite(grid[i, j]):
                ax.text(j, i, f"{grid[i, j]:.1f}", ha="center", va="center", fontsize=6, color="w")
    fig.colorbar(im, ax=ax, label="mean absolute CoT error")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_scenario_report(out: str | Path) -> Path:
    """``tables.md``, ``heatmap.png`` and ``best_<learner>.png`` of one scenario folder."""
    out = Path(out)
    meta = json.loads((out / "scenario.json").read_text())
    rows = _results(out)
    series = _predictions(out)
    name = meta["scenario"]
    _heatmap(out / "heatmap.png", rows, f"{name}: mean absolute error")
    figures = []
    for learner in sorted({r["learner"] for r in rows}):
        mine = [r for r in rows if r["learner"] == learner and np.isfinite(r["mean_abs_error"])]
        if not mine:
            continue
        best = min(mine, key=lambda r: r["mean_abs_error"])
        s = series[(learner, best["feature"])]
        path = out / f"best_{file_name(learner)}.png"
        _trajectory_figure(path, f"{name}: {learner_label(learner)} with {best['feature']} "
                           f"(mean error {best['mean_abs_error']:.2f})", {learner_label(learner): s["pred"]},
                           s["truth"], s["terrain"], s["phase"])
        figures.append(path.name)
    for stale in set(p.name for p in out.glob("best_*.png")) - set(figures):  # another run's learners
        (out / stale).unlink()
    title = f"# {name}" + (" (in-sample: learning and inference share walks)" if meta.get("in_sample") else "")
    text = [title, "", table(rows), "", *_pairs_line(meta), "![heat map](heatmap.png)", ""]
    text += [f"![{f}]({f})" for f in figures]
    (out / "tables.md").write_text("\n".join(text) + "\n")
    return out / "tables.md"


def _pairs_line(meta: dict) -> list[str]:
    """How many pairs each part's walk gave (scenario.json's ``pairs_by_part``)."""
    counts = meta.get("pairs_by_part")
    if not counts:
        return []
    parts = [("learning", p) for p in meta["learn"]] + [("inference", p) for p in meta["infer"]]
    listed = ", ".join(f"{Path(p['walk']).name}{' (' + Path(p['aerial']).name + ')' if p.get('aerial') else ''} "
                       f"{n}" for (_, p), n in zip(parts, counts))
    return [f"Pairs per part (learning, then inference): {listed}.", ""]


def _stage_table(stages: dict) -> list[str]:
    """Where the wall time went: generation, the pairs of all scenarios (features), then
    per scenario what was left of its pairs (loading), its cells (learning) and report, and the cells' time by learner (summed over workers)."""
    if not stages:
        return []
    lines = [f"Generation: {stages.get('generate_s', '?')} s. Pairs of every scenario (one pool): "
             f"{stages.get('pairs_s', '?')} s.", "",
             "| scenario | pairs (s) | cells (s) | report (s) | cell time by learner (s, all workers) |",
             "|---|---|---|---|---|"]
    for scenario, t in stages.items():
        if isinstance(t, dict):
            learners = ", ".join(f"{k} {v}" for k, v in t["cell_cpu_s_by_learner"].items())
            lines.append(f"| {scenario} | {t['pairs_s']} | {t['cells_s']} | {t['report_s']} | {learners} |")
    return lines + [""]


def run_lines(run: dict) -> list[str]:
    """The report's lines on the run (``run.json``): its commands, versions, wall time, stages,
    and whether its versions are the lock's."""
    if not run:
        return []
    lines = ["Made by:", "", "```", *run.get("commands", []), "```", "",
             f"Versions: `{json.dumps(run.get('software', {}))}`; wall time {run.get('wall_s', '?')} s"
             + (" (this run only: it resumed earlier work in this folder)." if run.get("resumed") else "."), ""]
    moved = drift_line(run["software"]) if "software" in run else None
    lines += [f"**Not the README's versions:** {moved}.", ""] if moved else [
        f"Versions: those of the lock (`{LOCK.name}`), as the README's tables.", ""]
    return lines + _stage_table(run.get("stages", {}))


def write_report(root: str | Path) -> Path:
    """``REPORT.md`` over every scenario folder under ``root``, with the run's commands; for
    a replicated run (``seed-<s>`` folders), each replicate's report and the verdicts."""
    root = Path(root)
    if seeds := replicates.seeds_in(root):
        from cotbench.experiments.verdicts import write_verdicts

        for seed in seeds:
            folder = replicates.folder(root, seed)
            write_scenario_report(folder) if (folder / "scenario.json").exists() else write_report(folder)
        return write_verdicts(root)
    folders = sorted(p.parent for p in root.glob("*/scenario.json"))
    if not root.is_dir() or not folders:
        raise ValueError(f"{root}: no scenario results here (a folder made by cotbench reproduce, with "
                         "<scenario>/scenario.json in it)")
    run = json.loads((root / "run.json").read_text()) if (root / "run.json").exists() else {}
    lines = ["# cotbench report", "", *run_lines(run)]
    for folder in folders:
        write_scenario_report(folder)
        body = (folder / "tables.md").read_text().splitlines()
        lines += [f"## {body[0].lstrip('# ')}", ""]
        lines += [line.replace("](", f"]({folder.name}/") if line.startswith("![") else line for line in body[1:]]
    (root / "REPORT.md").write_text("\n".join(lines) + "\n")
    return root / "REPORT.md"
