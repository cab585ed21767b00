"""Verdicts over replicates: every cell's interval, paired comparisons, the thesis' claims.

Reads the replicates' saved results (``<root>/seed-<s>/<scenario>/results.csv`` as
``reproduce --replicates`` writes them, or ``<root>/seed-<s>/results.csv`` from
``benchmark --replicates``) and writes ``verdicts.json`` (every number), ``REPORT.md``
(the tables) and one figure per scenario to ``root``. Everything is rendered from
``verdicts.json``, so the README's tables can be too (:func:`markdown_blocks`).

Per scenario: each cell's mean MAE over the replicates with a t and a BCa interval; each
cell's paired difference to the best cell with its intervals and Holm-corrected paired
t and Wilcoxon tests; each cell's probability of ranking first (a bootstrap over whole
replicates); the Friedman test as the omnibus. The same for the learners, each at the
feature with its lowest mean (a choice made on the same data: the cell tables are the
honest view), per scenario and pooled over the scenarios (the mean of the scenarios'
MAE, per replicate). Then the claims of ``claims.toml``.
"""

from __future__ import annotations

import csv
import json
import math
import tomllib
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cotbench.experiments import replicates, statistics  # noqa: E402
from cotbench.experiments.learners import label as learner_label  # noqa: E402
from cotbench.experiments.scenarios import SCENARIOS  # noqa: E402

CLAIMS = Path(__file__).with_name("claims.toml")
BOOTSTRAP_SEED = 0  # every bootstrap of the report: the same results give the same numbers
POOLED = "pooled"


class VerdictError(ValueError):
    """The replicates cannot be compared (missing, of other grids); one line says why."""


def _scores(root: Path) -> dict[str, dict[int, dict[tuple[str, str], float]]]:
    """MAE by scenario, seed and (learner, feature), from every replicate's results.csv."""
    seeds = replicates.seeds_in(root)
    if not seeds:
        raise VerdictError(f"{root}: no replicates here (seed-<s> folders, made by --replicates or --seeds)")
    found: dict[str, dict[int, dict[tuple[str, str], float]]] = {}
    for seed in seeds:
        here = replicates.folder(root, seed)
        folders = [here] if (here / "scenario.json").exists() else sorted(p.parent for p in here.glob("*/scenario.json"))
        for folder in folders:
            scenario = json.loads((folder / "scenario.json").read_text())["scenario"]
            with open(folder / "results.csv") as f:
                found.setdefault(scenario, {})[seed] = {(r["learner"], r["feature"]): float(r["mean_abs_error"])
                                                        for r in csv.DictReader(f)}
    for scenario, by_seed in found.items():
        if sorted(by_seed) != list(seeds):
            missing = sorted(set(seeds) - set(by_seed))
            raise VerdictError(f"{root}: scenario {scenario} has no results for seeds {missing}; re-run to finish them")
    return found


def _matrix(by_seed: dict[int, dict[tuple[str, str], float]]) -> tuple[list[tuple[str, str]], np.ndarray, list]:
    """The cells scored finitely on every replicate (replicates x cells), and the others."""
    seeds = sorted(by_seed)
    cells = sorted(set.intersection(*(set(by_seed[s]) for s in seeds)))
    kept = [c for c in cells if all(math.isfinite(by_seed[s][c]) for s in seeds)]
    dropped = sorted(set().union(*(set(by_seed[s]) for s in seeds)) - set(kept))
    return kept, np.array([[by_seed[s][c] for c in kept] for s in seeds]), dropped


def _interval(x: np.ndarray, resamples: int = statistics.RESAMPLES) -> dict[str, Any]:
    return {"mean": float(x.mean()), "sd": float(x.std(ddof=1)) if x.size > 1 else math.nan,
            "t_ci": statistics.t_interval(x), "bca_ci": statistics.bca_interval(x, BOOTSTRAP_SEED, resamples=resamples)}


def compare(scores: np.ndarray, resamples: int = statistics.RESAMPLES) -> dict[str, Any]:
    """Methods (columns) over replicates (rows): each one's interval, its paired
    difference to the best (lowest mean) with Holm-corrected tests, its probability of
    ranking first (``resamples`` bootstrap draws, as the BCa intervals), and the Friedman
    omnibus."""
    best = int(np.argmin(scores.mean(axis=0)))
    rows = []
    for j in range(scores.shape[1]):
        d = scores[:, j] - scores[:, best]
        p_t, p_w = statistics.paired_p(d) if j != best else (math.nan, math.nan)
        rows.append({**_interval(scores[:, j], resamples), "scores": scores[:, j].tolist(),
                     "diff": {**_interval(d, resamples), "p_t": p_t, "p_w": p_w,
                              "needed": statistics.replicates_needed(d) if j != best else math.nan}})
    for test in ("t", "w"):
        adjusted = statistics.holm(np.array([r["diff"][f"p_{test}"] for r in rows]))
        for r, p in zip(rows, adjusted):
            r["diff"][f"holm_{test}"] = float(p)
    for r, p in zip(rows, statistics.prob_first(scores, BOOTSTRAP_SEED, resamples)):
        r["p_first"] = float(p)
    return {"best": best, "rows": rows, "friedman_p": statistics.friedman_p(scores)}


def _learner_columns(cells: list[tuple[str, str]], scores: np.ndarray) -> tuple[list[tuple[str, str]], np.ndarray]:
    """Each learner at the feature of its lowest mean MAE (ties: the first name)."""
    means = scores.mean(axis=0)
    chosen = {}
    for j, (learner, _) in enumerate(cells):
        if learner not in chosen or means[j] < means[chosen[learner]]:
            chosen[learner] = j
    order = sorted(chosen)
    return [cells[chosen[n]] for n in order], scores[:, [chosen[n] for n in order]]


def analyse(root: str | Path) -> dict[str, Any]:
    """Every number of the verdict report, from the replicates' results under ``root``."""
    root = Path(root)
    found = _scores(root)
    seeds = sorted(next(iter(found.values())))
    scenarios = [s for s in SCENARIOS if s in found] + sorted(set(found) - set(SCENARIOS))
    out: dict[str, Any] = {"seeds": seeds, "confidence": statistics.CONFIDENCE, "alpha": statistics.ALPHA,
                           "resamples": statistics.RESAMPLES, "bootstrap_seed": BOOTSTRAP_SEED, "scenarios": {}}
    tables = {}
    for scenario in scenarios:
        cells, scores, dropped = _matrix(found[scenario])
        if not cells:
            raise VerdictError(f"{root}: scenario {scenario} has no cell scored on every replicate")
        tables[scenario] = (cells, scores)
        learners, learner_scores = _learner_columns(cells, scores)
        out["scenarios"][scenario] = {
            "cells": _named(cells, compare(scores)), "learners": _named(learners, compare(learner_scores)),
            "dropped": [list(c) for c in dropped]}
    pooled = _pooled(tables)
    if pooled is not None:
        out[POOLED] = pooled
    out["spread"] = {s: _spread(v) for s, v in out["scenarios"].items()}
    out["claims"] = evaluate_claims(tables, out["seeds"])
    run = root / "run.json"
    if run.exists():
        meta = json.loads(run.read_text())
        out["run"] = {k: meta.get(k) for k in ("commands", "software", "wall_s", "resumed", "stages")}
    return out


def _named(cells: list[tuple[str, str]], comparison: dict[str, Any]) -> dict[str, Any]:
    for (learner, feature), row in zip(cells, comparison["rows"]):
        row.update(learner=learner, feature=feature)
    return comparison


def _pooled(tables: dict[str, tuple[list, np.ndarray]]) -> dict[str, Any] | None:
    """The learners over every scenario: per replicate, the mean of the scenarios' MAE
    (each learner at its feature of each scenario). None unless a learner is in all."""
    columns = {s: _learner_columns(*t) for s, t in tables.items()}
    common = sorted(set.intersection(*({c[0] for c in cells} for cells, _ in columns.values())))
    if len(tables) < 2 or not common:
        return None
    stacked = np.stack([scores[:, [[c[0] for c in cells].index(n) for n in common]]
                        for cells, scores in columns.values()])  # scenarios x replicates x learners
    comparison = _named([(n, "") for n in common], compare(stacked.mean(axis=0)))
    for row in comparison["rows"]:
        row["features"] = {s: cells[[c[0] for c in cells].index(row["learner"])][1]
                           for s, (cells, _) in columns.items()}
    comparison["scenarios"] = list(tables)
    return {"learners": comparison}


def _spread(scenario: dict[str, Any]) -> dict[str, float]:
    """The sd of the best cell over the replicates, and of the paired difference between
    the two best learners (what a power calculation needs)."""
    cells, learners = scenario["cells"], scenario["learners"]
    order = np.argsort([r["mean"] for r in learners["rows"]])
    second = learners["rows"][order[1]]["diff"]["sd"] if len(order) > 1 else math.nan
    return {"sd_best_cell": cells["rows"][cells["best"]]["sd"], "sd_diff_two_best_learners": second}


# --- the claims ----------------------------------------------------------------------------

def load_claims(path: str | Path = CLAIMS) -> dict[str, Any]:
    """The claims file, checked (one line naming the file and the key)."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise VerdictError(f"{path}: cannot read the claims ({exc})") from None
    for i, claim in enumerate(raw.get("claim", [])):
        for key in ("id", "text", "better", "worse", "scenarios", "combine"):
            if key not in claim:
                raise VerdictError(f"{path}: claim[{i}].{key}: missing")
        if claim["combine"] not in ("each", "pooled"):
            raise VerdictError(f"{path}: claim[{i}].combine: expected 'each' or 'pooled', got {claim['combine']!r}")
    return raw


def feature_kind(name: str, claims: dict[str, Any]) -> str:
    """A feature name's kind for the claims: colour, geometric, colour-geometric or other."""
    parts = name.split()
    geometric = [p in claims["geometric_parts"] for p in parts]
    colour = [p in claims["colour_parts"] for p in parts]
    if not all(g or c for g, c in zip(geometric, colour)):
        return "other"
    return "geometric" if all(geometric) else "colour" if not any(geometric) else "colour-geometric"


def _side(side: dict[str, Any], other: dict[str, Any], scenario: str, tables: dict, claims: dict
          ) -> tuple[np.ndarray, str, tuple[str, str]] | None:
    """A side's scores in a scenario: its admitted cell of lowest mean (None: none admitted)."""
    scenario = side.get("scenario", scenario)
    if scenario not in tables:
        return None
    cells, scores = tables[scenario]
    learners = side.get("learners", "all")
    if learners == "rest":
        theirs = other.get("learners", "all")
        admitted = (lambda n: n not in theirs) if isinstance(theirs, list) else (lambda n: False)
    else:
        admitted = (lambda n: True) if learners == "all" else (lambda n: n in learners)
    kinds = side.get("features", "all")
    columns = [j for j, (learner, feature) in enumerate(cells) if admitted(learner)
               and (kinds == "all" or feature_kind(feature, claims) in kinds)]
    if not columns:
        return None
    j = min(columns, key=lambda j: scores[:, j].mean())
    return scores[:, j], scenario, cells[j]


def evaluate_claims(tables: dict[str, tuple[list, np.ndarray]], seeds: list[int],
                    path: str | Path = CLAIMS) -> list[dict[str, Any]]:
    """Each claim's tests (per scenario, or pooled), Holm over every test of the file,
    and its verdict with the replicates 80 % power would need where it is not separated."""
    claims = load_claims(path)
    results, tests = [], []
    for claim in claims.get("claim", []):
        wanted = list(tables) if claim["scenarios"] == "all" else [s for s in claim["scenarios"] if s in tables]
        per = []
        for scenario in wanted:
            better = _side(claim["better"], claim["worse"], scenario, tables, claims)
            worse = _side(claim["worse"], claim["better"], scenario, tables, claims)
            if better is not None and worse is not None:
                per.append((scenario, better, worse))
        groups = ([[p] for p in per] if claim["combine"] == "each" else [per] if per else [])
        entry = {k: claim.get(k) for k in ("id", "text", "source", "combine", "thesis_relative")}
        entry["tests"] = []
        for group in groups:
            d = np.mean([w[0] - b[0] for _, b, w in group], axis=0)
            base = np.mean([b[0] for _, b, _ in group], axis=0)
            p_t, p_w = statistics.paired_p(d)
            test = {"scenario": group[0][0] if len(group) == 1 else POOLED,
                    "better": [[b[1], *b[2]] for _, b, _ in group], "worse": [[w[1], *w[2]] for _, _, w in group],
                    "d": d.tolist(), **_interval(d), "p_t": p_t, "p_w": p_w,
                    "relative": _interval(d / base), "needed": statistics.replicates_needed(d)}
            entry["tests"].append(test)
            tests.append(test)
        results.append(entry)
    for test, p in zip(tests, statistics.holm(np.array([t["p_t"] for t in tests]))):
        test["holm_t"] = float(p)
        separated = np.isfinite(p) and p < statistics.ALPHA
        test["verdict"] = ("supported" if test["mean"] > 0 else "contradicted") if separated else "not separated"
    for entry in results:
        verdicts = [t["verdict"] for t in entry["tests"]]
        entry["verdict"] = ("untested" if not verdicts else "contradicted" if "contradicted" in verdicts
                            else "supported" if all(v == "supported" for v in verdicts) else "not separated")
        open_tests = [t["needed"] for t in entry["tests"] if t["verdict"] == "not separated"]
        entry["needed"] = max(open_tests) if open_tests else None
    return results


# --- writing -------------------------------------------------------------------------------

def write_verdicts(root: str | Path) -> Path:
    """``verdicts.json``, the figures and ``REPORT.md`` of the replicates under ``root``."""
    root = Path(root)
    verdicts = analyse(root)
    (root / "verdicts.json").write_text(json.dumps(statistics.json_ready(verdicts), indent=1, allow_nan=False))
    figures = [_figure(root / f"verdicts-{name}.png", name, part["learners"])
               for name, part in [*verdicts["scenarios"].items(), *([(POOLED, verdicts[POOLED])]
                                                                    if POOLED in verdicts else [])]]
    lines = ["# cotbench report: verdicts over replicates", "", *report_lines(verdicts), ""]
    lines += [f"![{f.stem}]({f.name})" for f in figures]
    seeds = verdicts["seeds"]
    lines += ["", "Each replicate's own report: " + ", ".join(
        f"[seed {s}]({replicates.folder('.', s).name}/REPORT.md)" for s in seeds
        if (replicates.folder(root, s) / "REPORT.md").exists()), ""]
    (root / "REPORT.md").write_text("\n".join(lines) + "\n")
    return root / "REPORT.md"


def _num(x: float | None, digits: int = 2) -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{digits}f}"


def _ci(row: dict[str, Any], key: str = "t_ci") -> str:
    low, high = row[key]
    return f"[{_num(low)}, {_num(high)}]"


def _p(p: float | None) -> str:
    if p is None or not math.isfinite(p):
        return "-"
    return "<0.001" if p < 0.001 else f"{p:.3f}"


def _needed(n: float | None) -> str:
    return "-" if n is None or (isinstance(n, float) and math.isnan(n)) else "∞" if math.isinf(n) else f"{n:.0f}"


def summary_table(verdicts: dict[str, Any]) -> str:
    """Per scenario and pooled: each learner (at its best feature) with its mean MAE and
    intervals, its paired gap to the best learner and the probability of ranking first."""
    n = len(verdicts["seeds"])
    lines = [f"| scenario | learner (feature) | MAE, mean of {n} | 95 % t CI | BCa CI | gap to best [t CI] "
             "| p (Holm: t / Wilcoxon) | P(first) |", "|---|---|---|---|---|---|---|---|"]
    parts = [*verdicts["scenarios"].items(), *([(POOLED, verdicts[POOLED])] if POOLED in verdicts else [])]
    for name, part in parts:
        learners = part["learners"]
        for i in np.argsort([r["mean"] for r in learners["rows"]], kind="stable"):
            r = learners["rows"][i]
            d = r["diff"]
            best = i == learners["best"]
            what = learner_label(r["learner"]) + (f" ({r['feature']})" if r["feature"] else "")
            gap = "best" if best else f"{_num(d['mean'])} {_ci(d)}"
            p = "" if best else f"{_p(d['holm_t'])} / {_p(d['holm_w'])}"
            cells = [name if best else "", what, _num(r["mean"]), _ci(r), _ci(r, "bca_ci"), gap, p, _num(r["p_first"])]
            if best:
                cells[1:3] = [f"**{c}**" for c in cells[1:3]]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def claims_table(verdicts: dict[str, Any]) -> str:
    """The thesis' claims: each test's estimate (worse - better, CoT), interval, Holm p
    and verdict, and the replicates 80 % power would need where it is not separated."""
    lines = ["| claim | test | estimate (MAE gap) [95 % t CI] | relative | p (Holm, t) | verdict | replicates for 80 % power |",
             "|---|---|---|---|---|---|---|"]
    for claim in verdicts["claims"]:
        first = True
        for t in claim["tests"]:
            relative = f"{100 * t['relative']['mean']:+.0f} %" if t["relative"]["mean"] is not None else "-"
            lines.append("| " + " | ".join([
                f"{claim['text']} (**{claim['verdict']}**)" if first else "", t["scenario"],
                f"{_num(t['mean'])} {_ci(t)}", relative, _p(t["holm_t"]), t["verdict"],
                _needed(t["needed"]) if t["verdict"] == "not separated" else "-"]) + " |")
            first = False
        if not claim["tests"]:
            lines.append(f"| {claim['text']} (**untested**) | no scenario holds both sides | - | - | - | - | - |")
    return "\n".join(lines)


def spread_table(verdicts: dict[str, Any]) -> str:
    """The spread over replicates: sd of the best cell, sd of the two best learners' gap."""
    lines = ["| scenario | best cell | its sd over replicates | sd of the two best learners' paired gap |",
             "|---|---|---|---|"]
    for name, part in verdicts["scenarios"].items():
        best = part["cells"]["rows"][part["cells"]["best"]]
        lines.append(f"| {name} | {learner_label(best['learner'])}, {best['feature']}: {_num(best['mean'])} "
                     f"| {_num(verdicts['spread'][name]['sd_best_cell'])} "
                     f"| {_num(verdicts['spread'][name]['sd_diff_two_best_learners'])} |")
    return "\n".join(lines)


def cell_table(part: dict[str, Any]) -> str:
    """Every cell of a scenario: mean and intervals, gap to the best cell, tests, P(first)."""
    cells = part["cells"]
    lines = ["| learner | feature | MAE | t CI | BCa CI | gap to best [t CI] | p (Holm: t / W) | P(first) |",
             "|---|---|---|---|---|---|---|---|"]
    for i in np.argsort([r["mean"] for r in cells["rows"]], kind="stable"):
        r, d = cells["rows"][i], cells["rows"][i]["diff"]
        best = i == cells["best"]
        lines.append("| " + " | ".join([
            learner_label(r["learner"]), r["feature"], _num(r["mean"]), _ci(r), _ci(r, "bca_ci"),
            "best" if best else f"{_num(d['mean'])} {_ci(d)}", "" if best else f"{_p(d['holm_t'])} / {_p(d['holm_w'])}",
            _num(r["p_first"])]) + " |")
    return "\n".join(lines)


def report_lines(verdicts: dict[str, Any]) -> list[str]:
    """REPORT.md's body: how to read it, the claims, the summary, the spread, every cell."""
    seeds = verdicts["seeds"]
    lines = [f"{len(seeds)} replicates (dataset seeds {', '.join(map(str, seeds))}); each interval is 95 % over the "
             "replicates (the unit of every interval and test), paired across learners and features (every one "
             "is scored on the same replicates). Tests are two-sided and Holm-corrected within each table's "
             "family; the verdicts use the paired t-test (the Wilcoxon signed-rank test is beside it: with 5 "
             "replicates it cannot go below p = 0.0625). P(first): the probability of the lowest mean, from "
             f"{verdicts['resamples']} bootstrap resamples of whole replicates (seed {verdicts['bootstrap_seed']}).",
             ""]
    run = verdicts.get("run") or {}
    if run.get("commands"):
        lines += ["Made by:", "", "```", run["commands"][0], "```", "",
                  f"Wall time {run.get('wall_s', '?')} s" + (" (this run only: it resumed earlier work)."
                                                              if run.get("resumed") else "."), ""]
    lines += ["## The thesis' claims", "", f"Written before the run in `{CLAIMS.name}`; a claim's estimate is the "
              "worse side's MAE minus the better side's (positive: as the thesis says).", "", claims_table(verdicts),
              "", "## Learners", "",
              "Each learner at the feature with its lowest mean MAE: this choice is made on the same replicates, "
              "so a learner's row flatters it a little; the cell tables below are the honest view. `pooled`: the "
              "mean over the scenarios of each learner's MAE, per replicate.", "", summary_table(verdicts), "",
              "## Spread", "", spread_table(verdicts), ""]
    for name, part in verdicts["scenarios"].items():
        friedman = _p(part["cells"]["friedman_p"])
        lines += [f"## {name}: every cell", "", f"Friedman omnibus over the cells: p = {friedman}.", "",
                  cell_table(part), ""]
        if part["dropped"]:
            lines += ["Not scored on every replicate, so left out: "
                      + ", ".join(f"{learner_label(a)} {b}" for a, b in part["dropped"]), ""]
    return lines


def _figure(path: Path, name: str, learners: dict[str, Any]) -> Path:
    """Each learner's MAE per replicate (dots), its mean and 95 % t interval."""
    rows = learners["rows"]
    fig, ax = plt.subplots(figsize=(1.6 + 1.1 * len(rows), 3.4))
    for i, r in enumerate(rows):
        scores = np.asarray(r["scores"])
        jitter = np.linspace(-0.15, 0.15, scores.size)
        ax.plot(i + jitter, scores, "o", ms=3.5, alpha=0.6, color="C0")
        low, high = r["t_ci"]
        ax.errorbar(i + 0.3, r["mean"], yerr=[[r["mean"] - low], [high - r["mean"]]], fmt="s", color="k", capsize=3)
    ax.set_xticks(range(len(rows)), [learner_label(r["learner"]) + (f"\n{r['feature']}" if r["feature"] else "")
                                     for r in rows], fontsize=7)
    ax.set_ylabel("mean absolute CoT error")
    ax.set_title(f"{name}: per replicate (dots), mean and 95 % t interval ({len(rows[0]['scores'])} replicates)",
                 fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def markdown_blocks(verdicts: dict[str, Any]) -> dict[str, str]:
    """The README's tables of a replicated run, by block name."""
    return {"claims": claims_table(verdicts), "learners": summary_table(verdicts), "spread": spread_table(verdicts)}
