"""The README's result tables are what their committed result files say."""

from pathlib import Path

from cotbench.experiments.readme_tables import BLOCK, render

ROOT = Path(__file__).resolve().parents[2]


def test_the_readmes_result_tables_are_rendered_from_the_committed_results():
    text = (ROOT / "README.md").read_text()
    assert BLOCK.search(text), "README.md has no results block"
    assert render(text, ROOT / "docs" / "results") == text, "stale tables: run `cotbench readme`"
