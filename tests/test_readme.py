"""The README as a contract (issue 13): every Python block runs as written, and every console block's
``$ command`` prints what the README shows.

Matching of console output: line by line; a line ``...`` stands for any number of lines, ``...`` inside a
line for any text; trailing blanks are ignored.  A command exits 0 unless its block's last line is
``[exit N]`` (then N).  The blocks run in a scratch directory holding
``design.toml`` (a copy of ``examples/design.toml``, the file the README's workflow writes) and
``uncertainty.toml`` (of ``examples/uncertainty.toml``), so the
README's relative paths work.  Every block runs, the ``tune`` example too (about 8 s).
"""

from __future__ import annotations

import contextlib
import io
import re
import shlex
import shutil
from pathlib import Path

import pytest

from reactionboom.cli import main

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
BLOCKS = re.findall(r"```(\w+)\n(.*?)```", README, re.S)
PYTHON = [body for lang, body in BLOCKS if lang == "python"]
CONSOLE = []
for _lang, _body in ((lang, body) for lang, body in BLOCKS if lang == "console"):
    for _chunk in re.split(r"(?m)^(?=\$ )", _body):
        if _chunk.startswith("$ "):
            _command, _, _output = _chunk.partition("\n")
            CONSOLE.append((_command[2:].strip(), _output))


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    shutil.copy(ROOT / "examples" / "design.toml", tmp_path / "design.toml")
    shutil.copy(ROOT / "examples" / "uncertainty.toml", tmp_path / "uncertainty.toml")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_readme_has_blocks():
    assert len(PYTHON) >= 4 and len(CONSOLE) >= 3


@pytest.mark.parametrize("code", PYTHON, ids=[f"python{k}" for k in range(len(PYTHON))])
def test_python_block_runs(scratch, code):
    namespace = {"__name__": "readme"}
    exec(compile(code, "README.md", "exec"), namespace)
    for name, value in list(namespace.items()):
        if name.startswith("test_") and callable(value):
            value()  # the CI example's tests


def matches(expected: str, actual: str) -> bool:
    want = [line.rstrip() for line in expected.rstrip("\n").splitlines()]
    have = [line.rstrip() for line in actual.rstrip("\n").splitlines()]
    pattern = "".join(r"(?:.*\n)*?" if line.strip() == "..." else
                        ".*".join(map(re.escape, line.split("..."))) + r"\n" for line in want)
    return re.fullmatch(pattern, "\n".join(have) + "\n") is not None


def test_the_matcher():
    assert matches("a\n...\nd 1 ... s\n", "a\nb\nc\nd 1 (5 s) s\n")
    assert not matches("a\nd\n", "a\nb\nd\n")


@pytest.mark.parametrize("command, expected", CONSOLE, ids=[c for c, _ in CONSOLE])
def test_console_block_prints_what_the_readme_shows(scratch, command, expected):
    argv = shlex.split(command)
    assert argv[0] == "reactionboom"
    if "--write-config" in argv:  # as on a fresh machine: the file the command writes is not there yet
        (scratch / argv[argv.index("--write-config") + 1]).unlink(missing_ok=True)
    status_line = re.search(r"(?m)^\[exit (\d)\]\n?\Z", expected)  # a last line "[exit 1]": the status shown
    want_status = int(status_line[1]) if status_line else 0
    expected = expected[:status_line.start()] if status_line else expected
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main(argv[1:])
    assert status == want_status
    assert matches(expected, out.getvalue()), f"README shows:\n{expected}\nthe command prints:\n{out.getvalue()}"
