"""The worked example of README.md: run the command shown there and check every line.

Numbers must agree to the digits printed (a relative 1 %, absolute 2 in the last
digit, since another BLAS may round the fits differently); the FMU's deviation from
identify's prediction, printed as ``6.0e-12``, must be below 1e-6 of the force range.
"""

import os
import re

import pytest

from shockfmu.identify.cli import main

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
NUM = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def readme_block():
    with open(os.path.join(ROOT, "README.md")) as fh:
        text = fh.read()
    start = text.index("$ shockfmu identify docs/examples/rack_pinion_bench.csv")
    block = text[start:text.index("```", start)].strip().splitlines()
    return block[0][2:].split()[2:], block[1:]


def same(expected, got):
    if NUM.sub("#", expected) != NUM.sub("#", got):
        return False
    for a, b in zip(NUM.findall(expected), NUM.findall(got)):
        x, y = float(a), float(b)
        if "e-" in a:  # the FMU's deviation: any value at rounding level
            if not (x < 1e-6 and y < 1e-6):
                return False
            continue
        digits = len(a.split(".")[1]) if "." in a else 0
        if abs(x - y) > max(0.01 * abs(x), 2 * 10.0 ** -digits):
            return False
    return True


def test_readme_worked_example(tmp_path, capsys, monkeypatch):
    argv, expected = readme_block()
    monkeypatch.chdir(ROOT)
    out = str(tmp_path / "bench")
    argv = [a if a != "out/bench" else out for a in argv]
    assert main(argv) == 0
    got = capsys.readouterr().out.replace(out, "out/bench").strip().splitlines()
    assert len(got) == len(expected), got
    for e, g in zip(expected, got):
        assert same(e, g), (e, g)


def test_comparison_can_fail():
    assert not same("force NRMSE 0.0422", "force NRMSE 0.0480")
    assert not same("misses backlash", "misses compliance")
    assert same("extended 0.0422 (reduction 93.9 %)", "extended 0.0423 (reduction 93.8 %)")
