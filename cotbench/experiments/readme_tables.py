"""The README's result tables, rendered from result files committed beside it.

A block in README.md reads::

    <!-- results: quick/claims -->
    ... (rendered: the claims table of docs/results/quick.json) ...
    <!-- /results -->

and ``cotbench readme`` rewrites every block from its file (``verdicts.json`` of a
replicated run, or ``morris.json`` of the ground's sensitivity study, copied to
``docs/results/<name>.json``), so a table cannot go stale against the results it shows;
``--check`` only says whether one would change.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from cotbench.experiments import sensitivity, verdicts

BLOCK = re.compile(r"(<!-- results: (?P<name>[\w.-]+)/(?P<table>[\w-]+) -->\n)(?P<body>.*?)(<!-- /results -->)",
                   re.S)


def render(readme: str, results: Path) -> str:
    """``readme`` with every results block rendered from ``results/<name>.json``."""
    loaded: dict[str, dict[str, str]] = {}

    def block(match: re.Match) -> str:
        name, table = match["name"], match["table"]
        if name not in loaded:
            path = results / f"{name}.json"
            try:
                results_of = json.loads(path.read_text())
                blocks = sensitivity.markdown_blocks if results_of.get("kind") == "morris" else verdicts.markdown_blocks
                loaded[name] = blocks(results_of)
            except (OSError, ValueError) as exc:
                raise ValueError(f"{path}: cannot render the README's {name} tables ({exc})") from None
        if table not in loaded[name]:
            raise ValueError(f"README block {name}/{table}: expected one of {', '.join(loaded[name])}")
        return f"{match[1]}{loaded[name][table]}\n{match[5]}"

    return BLOCK.sub(block, readme)


def update(readme: Path, results: Path, check: bool = False) -> bool:
    """Render ``readme``'s blocks; write it unless ``check``. Whether anything changed."""
    text = readme.read_text()
    rendered = render(text, results)
    if rendered != text and not check:
        readme.write_text(rendered)
    return rendered != text
