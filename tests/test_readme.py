"""The README's results table is what the code produces, not typed in."""

from pathlib import Path

from rotorlab.analysis.results import results_markdown


def test_readme_results_table_is_produced_by_the_code():
    text = (Path(__file__).parent.parent / "README.md").read_text()
    begin, end = "<!-- results:begin -->\n", "<!-- results:end -->"
    assert begin in text and end in text
    table = text.split(begin, 1)[1].split(end, 1)[0].strip()
    assert table == results_markdown().strip()
