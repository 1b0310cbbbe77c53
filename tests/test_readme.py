"""The README's results table is what the code produces, not typed in."""

from pathlib import Path

from rotorlab.analysis.results import results_markdown


def _section(marker: str) -> str:
    # the README's text between <!-- marker:begin --> and <!-- marker:end -->
    text = (Path(__file__).parent.parent / "README.md").read_text()
    begin, end = f"<!-- {marker}:begin -->\n", f"<!-- {marker}:end -->"
    assert begin in text and end in text
    return text.split(begin, 1)[1].split(end, 1)[0].strip()


def test_readme_results_table_is_produced_by_the_code():
    assert _section("results") == results_markdown().strip()


def test_readme_comparison_tables_are_produced_by_the_code():
    from rotorlab.studies.tables import readme_markdown

    assert _section("comparison") == readme_markdown().strip()


def test_readme_allocation_table_is_produced_by_the_code():
    from rotorlab.studies.tables import allocation_markdown

    assert _section("allocation") == allocation_markdown().strip()


def test_readme_python_example_runs_and_does_what_it_says(tmp_path, monkeypatch, capsys):
    import re

    text = (Path(__file__).parent.parent / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "the README shows no Python example"
    monkeypatch.chdir(tmp_path)
    for code in blocks:
        env: dict = {}
        exec(compile(code, "README.md", "exec"), env)
    out = capsys.readouterr().out.split("\n")
    assert out[0].startswith("ok ")                       # the LQR run with its gust
    assert out[1].startswith("ok ") and float(out[1].split()[1]) < 1e-3   # your own PD
    assert 0.0 < float(out[2]) < 0.5                      # the nominal LQR on +-10 % mass
    assert (tmp_path / "out" / "python" / "trajectory.csv").is_file()
    assert (tmp_path / "out" / "python" / "animation.gif").is_file()
    assert (tmp_path / "out" / "python" / "report.html").is_file()
