"""The README's Python session runs as it stands: the block after its marker is executed
in a folder whose ``workflows/demo.yaml`` is the real demo workflow with the fake engine
(tests/fake_engine.py) as its executable, so the session is the user's, minus LIGGGHTS."""

import re

import pytest

from tests.conftest import REPO
from tests.fake_engine import calls, fake_engine

MARKER = "<!-- readme-session:"


def session_code() -> str:
    text = (REPO / "README.md").read_text()
    assert text.count(MARKER) == 1, "the README has one marked session"
    after = text.split(MARKER, 1)[1]
    block = re.match(r"[^\n]*\n```python\n(.*?)\n```", after, re.S)
    assert block, "the marker is followed by a python block"
    return block.group(1)


def test_the_readme_session_runs_and_its_results_hang_together(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    engine = fake_engine(tmp_path / "engine")
    demo = (REPO / "workflows" / "demo.yaml").read_text()
    assert "executable: liggghts" in demo
    (tmp_path / "workflows").mkdir()
    (tmp_path / "workflows" / "demo.yaml").write_text(
        demo.replace("executable: liggghts", f"executable: {engine}")
    )
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(session_code(), "README.md session", "exec"), namespace)

    result, runs, answer = namespace["result"], namespace["runs"], namespace["answer"]
    levels = namespace["workflow"].calibration.levels
    assert len(calls(engine)) == levels == len(runs)  # one engine run per factorial level
    assert set(runs["status"]) == {"complete"}
    assert sorted(runs["rolling_friction"]) == pytest.approx(
        [0.05 + 0.4 * k / (levels - 1) for k in range(levels)]
    )
    low, high = result.region.extents["rolling_friction"]
    assert 0.05 <= low <= answer["rolling_friction"] <= high <= 0.45
    assert result.region.contains(answer) == (
        result.region.probability(answer) >= result.region.level
    )
    figure = tmp_path / "runs" / "demo" / "aor_against_rolling_friction.png"
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and figure.stat().st_size > 5000
    out = capsys.readouterr().out
    assert out.startswith(f"{result.verdict} {answer}")
    assert "figures: ['calibration.png', 'convergence.png']" in out
