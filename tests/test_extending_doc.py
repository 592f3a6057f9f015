"""docs/extending.md runs as written: its python blocks, its files and its ``peintre`` commands."""

from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys
import types
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "extending.md"
BLOCKS = re.findall(r"```(python|console)\n(.*?)```", DOC.read_text(), flags=re.S)
FILE = re.compile(r"# file: (\S+)\n")
SNIPPETS = [code for lang, code in BLOCKS if lang == "python" and not FILE.match(code)]


def test_the_doc_has_four_recipes():
    assert len(re.findall(r"^## Recipe \d", DOC.read_text(), flags=re.M)) == 4
    # the opening example and three recipes in this process; the fourth recipe is a file run from the shell
    assert len(SNIPPETS) == 4 and any(FILE.match(code) for _, code in BLOCKS)


@pytest.mark.parametrize("k", range(len(SNIPPETS)), ids=lambda k: f"recipe-{k}" if k else "opening")
def test_recipe_runs(k, capsys, monkeypatch):
    module = types.ModuleType(f"extending_recipe_{k + 1}")  # a real module: dataclasses look their module up
    monkeypatch.setitem(sys.modules, module.__name__, module)
    exec(compile(SNIPPETS[k], f"{DOC}:recipe-{k + 1}", "exec"), module.__dict__)
    out = capsys.readouterr().out
    assert "python" in out or "overrides" in out  # each block prints which engine ran and why


def test_the_experiment_recipe_runs_from_the_command_line(tmp_path):
    for lang, code in BLOCKS:
        m = FILE.match(code)
        if lang == "python" and m:
            (tmp_path / m.group(1)).write_text(code)
    commands = [line[2:] for lang, code in BLOCKS if lang == "console" for line in code.splitlines()
                if line.startswith("$ peintre ")]
    assert commands
    path = os.pathsep.join(str(Path(p).resolve()) for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p)
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": path}
    for cmd in commands:
        argv = shlex.split(cmd)[1:]
        out = subprocess.run([sys.executable, "-m", "peintre", *argv], capture_output=True, text=True, env=env,
                             cwd=tmp_path, timeout=300)
        assert out.returncode == 0, out.stderr
    data = json.loads((tmp_path / "out" / "hold-pd-gravity" / "metrics.json").read_text())
    assert data["status"] == "ok" and data["params"]["duration"] == 1.0
    assert data["metrics"]["final_error_rad"] < 1e-2  # 3.9e-3 rad measured after 1 s
    assert data["meta"]["engine"] == "compiled" and data["meta"]["engine_reason"] == ""
