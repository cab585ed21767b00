"""``cotbench generate``: a dataset from a recipe (replicates too)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cotbench.cli.arguments import out_folder
from cotbench.cli.common import chosen_replicates, long_run_arguments, scheduler_of
from cotbench.data import recipes
from cotbench.locks import FolderBusy


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("generate", help="generate a dataset from a recipe")
    p.add_argument("recipe", help=f"recipe TOML, or a bundled one: {', '.join(recipes.names())}")
    p.add_argument("--out", type=out_folder, required=True, help="dataset folder (created; re-run to resume)")
    long_run_arguments(p, "generate", "--out", "one episode")
    p.set_defaults(func=handle, parser=p)


def handle(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.data.generate import GenerateError, generate_many
    from cotbench.experiments import replicates
    from cotbench.data.recipe import load_recipe

    try:
        path = recipes.resolve(args.recipe)
        if not path.exists():
            parser.error(f"{args.recipe}: no such recipe file, nor a bundled recipe ({', '.join(recipes.names())})")
        chosen = chosen_replicates(args)
        runs = ([(load_recipe(path), Path(args.out))] if chosen is None else
                [(load_recipe(path, seed=s), replicates.folder(args.out, s)) for s in chosen])
    except ValueError as exc:
        parser.error(str(exc))
    try:
        done = generate_many(runs, workers=args.workers, scheduler=scheduler_of(args), progress=sys.stderr.isatty(),
                             overwrite=args.overwrite, task_timeout_s=args.task_timeout)
    except (GenerateError, FolderBusy) as exc:
        parser.error(str(exc))
    total = sum(len(recipe.jobs) for recipe, _ in runs)
    where = f" ({len(runs)} replicates)" if chosen is not None else ""
    print(f"{args.out}: {len(done)} episodes generated, {total - len(done)} already there{where}")
    return 0
