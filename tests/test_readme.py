"""The README's Python example runs as written, and its two fresh-machine commands exist."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_readme_python_example_runs(tmp_path, monkeypatch):
    import matplotlib
    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    code = re.search(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S).group(1)
    ns: dict = {}
    exec(compile(code, "README.md", "exec"), ns)
    assert (tmp_path / "ex1.csv").stat().st_size > 1000
    assert (tmp_path / "ex1.html").stat().st_size > 100_000
    assert ns["r"].finished and ns["s"].speeds.size == 1000


def test_readme_names_exactly_two_fresh_machine_commands_and_ci_runs_the_test_one():
    text = (ROOT / "README.md").read_text()
    section = text.split("## On a fresh machine", 1)[1].split("\n## ", 1)[0]
    commands = [l.strip() for l in section.splitlines() if l.startswith("    ")]
    assert commands == ["bash tools/reproduce.sh", "bash tools/test.sh"]
    assert "bash tools/test.sh" in (ROOT / ".ci" / "run").read_text()
    assert "pinmm reproduce" in (ROOT / "tools" / "reproduce.sh").read_text()
