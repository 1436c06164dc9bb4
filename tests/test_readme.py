"""The outputs README.md shows are what the commands print today.

Every fenced block of README.md opened with ```` ```console ```` holds commands (lines
starting with ``$ ``) each followed by the output it prints. This test runs every such
command in a temporary folder (with ``fmus/``, ``ssp/`` and ``docs/`` of the repository
linked into it, so the relative paths of the README work and nothing is written into the
tree) and compares the printed lines with the shown ones, doctest-style: ``...`` stands
for any text (a wall time, a speed) and a line of ``...`` alone for any lines; everything
else, every digit included, must match. A changed number fails here until the README says
it. Trailing spaces do not count.

The same run of the built-in scenario (``$ shockfmu cosim``) also checks the README's
explanation of the results: every column of its ``results.csv`` and every column of its
energy ledger is explained, with the unit the CSV header gives.
"""

from __future__ import annotations

import doctest
import functools
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from shockfmu.fmu.build import ensure_built

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
LINKED = ("fmus", "ssp", "docs")  # what the README's commands name by relative path
FLAGS = doctest.ELLIPSIS
TIMEOUT = 300  # [s] per command; the slowest shown command takes a few seconds


def console_blocks(text):
    """The ```` ```console ```` blocks of a Markdown text.

    Parameters
    ----------
    text : str
        The Markdown.

    Returns
    -------
    list of tuple of (int, list of tuple of (str, str))
        Per block its line number and its ``(command, expected output)`` pairs.
    """
    blocks = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].strip() == "```console":
            start = i + 1
            body = []
            i += 1
            while i < len(lines) and lines[i].strip() != "```":
                body.append(lines[i])
                i += 1
            pairs = []
            for line in body:
                if line.startswith("$ "):
                    pairs.append([line[2:].strip(), []])
                elif pairs:
                    pairs[-1][1].append(line.rstrip())
                elif line.strip():
                    raise ValueError(f"README.md:{start + 1}: console block output before "
                                     f"any '$ ' command: {line!r}")
            blocks.append((start, [(c, "\n".join(out).strip("\n")) for c, out in pairs]))
        i += 1
    return blocks


def matches(expected, got):
    """Whether printed output is what the README shows (``...`` matches anything).

    Parameters
    ----------
    expected : str
        The shown output.
    got : str
        The printed output.

    Returns
    -------
    bool
        True when every line agrees, ``...`` standing for any text.
    """
    return doctest.OutputChecker().check_output(expected + "\n", got + "\n", FLAGS)


BLOCKS = console_blocks(README.read_text(encoding="utf-8"))
COMMANDS = [(line, cmd, out) for line, pairs in BLOCKS for cmd, out in pairs]
# A console block is one shell session: a command may read what the ones above it in
# its block wrote (``head -3 viscous.csv`` after ``fmpy simulate ... viscous.csv``), and
# the tests of one block can land on different xdist workers, each with its own folder.
BEFORE = {(line, cmd): tuple(c for c, _ in pairs[:k]) for line, pairs in BLOCKS
          for k, (cmd, _) in enumerate(pairs)}


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    ensure_built()  # fmus/ as `shockfmu build` leaves it (the fmpy command reads it)
    d = tmp_path_factory.mktemp("readme")
    for name in LINKED:
        (d / name).symlink_to(ROOT / name, target_is_directory=True)
    return d


@functools.lru_cache(maxsize=None)
def _run(cmd, cwd):
    env = dict(os.environ, MPLBACKEND="Agg",
               PATH=str(Path(sys.executable).parent) + os.pathsep + os.environ.get("PATH", ""))
    proc = subprocess.run(["bash", "-c", cmd], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=TIMEOUT)
    assert proc.returncode == 0, f"{cmd!r} failed ({proc.returncode}):\n{proc.stderr}"
    return "\n".join(line.rstrip() for line in proc.stdout.strip("\n").splitlines())


def test_the_readme_has_console_blocks():
    cmds = [cmd for _, cmd, _ in COMMANDS]
    assert "shockfmu cosim" in cmds and "shockfmu bench" in cmds, cmds


@pytest.mark.parametrize("line, cmd, expected", COMMANDS,
                         ids=[f"README.md:{line}:{cmd.split(' --')[0][:40]}"
                              for line, cmd, _ in COMMANDS])
def test_readme_console_output(workdir, line, cmd, expected):
    for before in BEFORE[line, cmd]:  # (each runs once in a worker: _run is cached)
        _run(before, str(workdir))
    got = _run(cmd, str(workdir))
    if not matches(expected, got):
        diff = doctest.OutputChecker().output_difference(
            doctest.Example(cmd, expected + "\n"), got + "\n", FLAGS)
        pytest.fail(f"README.md:{line}: `{cmd}` prints something else than shown; update "
                    f"the README (or the code) so that they agree.\n{diff}")


# --- the explanation of the results ---------------------------------------------------

def section(text, title):
    """The body of the README section with this title (up to the next heading).

    Parameters
    ----------
    text : str
        The Markdown.
    title : str
        The heading's text, without the ``#``.

    Returns
    -------
    str
        The lines between the heading and the next heading of any level.
    """
    m = re.search(rf"^#+ {re.escape(title)}\n(.*?)(?=^#)", text + "\n#", re.M | re.S)
    assert m, f"README.md has no section {title!r}"
    return m.group(1)


def explained(text, title):
    """The first cells of a README section's tables: ``{name: unit}``.

    Parameters
    ----------
    text : str
        The Markdown.
    title : str
        The section's heading.

    Returns
    -------
    dict of str to str
        Every name in backquotes of a table row's first cell (``a``, ``b`` both count)
        and the row's second cell.
    """
    names = {}
    for row in section(text, title).splitlines():
        cells = [c.strip() for c in row.strip().strip("|").split("|")]
        if not row.startswith("|") or len(cells) < 3 or set(cells[0]) <= {"-", ":"}:
            continue
        for name in re.findall(r"`([^`]+)`", cells[0]):
            names[name] = cells[1]
    return names


CSV_SECTION = "Columns of `results.csv`"
LEDGER_SECTION = "The energy ledger"


@pytest.fixture(scope="module")
def cosim_dir(workdir):
    _run("shockfmu cosim", str(workdir))
    return workdir / "out" / "cosim"


def test_every_csv_column_is_explained_with_its_unit(cosim_dir):
    header = (cosim_dir / "results.csv").read_text(encoding="utf-8").splitlines()[0]
    shown = explained(README.read_text(encoding="utf-8"), CSV_SECTION)
    missing, wrong = [], []
    for col in header.split(","):
        name, unit = re.fullmatch(r"(.*) \[(.*)\]", col).groups()
        if name not in shown:
            missing.append(col)
        elif shown[name] != unit:
            wrong.append(f"{name}: README says {shown[name]!r}, the CSV {unit!r}")
    assert not missing, f"README section {CSV_SECTION!r} does not explain {missing}"
    assert not wrong, wrong


def test_every_ledger_column_is_explained():
    # The shown output of `shockfmu cosim` is what it prints (test above).
    text = README.read_text(encoding="utf-8")
    shown = explained(text, LEDGER_SECTION)
    cosim = next(out for _, cmd, out in COMMANDS if cmd == "shockfmu cosim")
    lines = cosim.splitlines()
    head = lines[next(i for i, s in enumerate(lines) if s.startswith("energy ledger")) + 1]
    columns = re.split(r"\s{2,}", head.strip())
    missing = [c for c in columns if c not in shown]
    assert not missing, f"README section {LEDGER_SECTION!r} does not explain {missing}"


def test_the_comparison_can_fail():
    assert matches("K_eq = -470.2 N/m", "K_eq = -470.2 N/m")
    assert not matches("K_eq = -470.2 N/m", "K_eq = -470.4 N/m")
    assert matches("(run in ... s, ... x real time)", "(run in 1.89 s, 31.8 x real time)")
    assert matches("a\n...\nz", "a\nb\nc\nz")
    assert not matches("a\nz", "a\nb\nz")
    assert not matches("a", "a\nextra line")
    blocks = console_blocks("```console\n$ echo 1\n1\n$ true\n```\n```\n$ not console\n```")
    assert blocks == [(1, [("echo 1", "1"), ("true", "")])]
