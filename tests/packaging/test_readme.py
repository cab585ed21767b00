"""The README's result tables are what their committed result files say."""

from pathlib import Path

import pytest

from cotbench.experiments.readme_tables import BLOCK, render

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("readme", ["README.md", "sim/terrain/README.md"])
def test_the_readmes_result_tables_are_rendered_from_the_committed_results(readme):
    text = (ROOT / readme).read_text()
    assert BLOCK.search(text), f"{readme} has no results block"
    assert render(text, ROOT / "docs" / "results") == text, f"stale tables: run `cotbench readme --readme {readme}`"
