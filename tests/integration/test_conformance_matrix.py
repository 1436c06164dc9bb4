"""The conformance matrix: every shipped system means the same in every importer.

For each ``ssp/*.ssd`` at its declared step (see :mod:`conformance`, same folder), over
``T_RUN`` seconds: harvested power, RMS absorber velocity and Wk-weighted body
acceleration agree

* within 1 % between importers running the same algorithm (shockfmu's Jacobi without
  feed-through re-reads, libcosim, ecos): the same scheme on the same FMUs, so the
  difference is rounding (libcosim counts time in integer nanoseconds) and, for ecos,
  its CSV's 6 decimals;
* within 2 % between Gauss-Seidel and Jacobi: the declared step is converged enough
  for the scheme not to matter (the 1 ms step shipped before gave 19 % less power in
  Jacobi on the MMR car; see ``VEHICLE_STEP`` in :mod:`shockfmu.scenarios.systems`).

ecos runs when its binary does (it needs libtbb12); otherwise its column is skipped with
the reason. Comparisons are between importers only, never against fixed numbers.
"""

import dataclasses

import pytest

import conformance as conf  # noqa: E402 (same folder)
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.pack import pack_system
from shockfmu.ssp.ssd import read_ssd

T_RUN = conf.STOP_TIME
SAME = 0.01
ACROSS = 0.02
FIGURES = tuple(f for f, _ in conf.FIGURES)
ECOS, ECOS_WHY = conf.ecos_command()


@pytest.fixture(scope="module", autouse=True)
def fmus():
    return ensure_built()


@pytest.fixture(scope="module")
def rows(tmp_path_factory):
    """System stem -> importer -> figures, computed once per system when first asked."""
    tmp = tmp_path_factory.mktemp("conformance")
    cache = {}

    def get(ssd):
        if ssd.stem not in cache:
            system = read_ssd(ssd)
            system = dataclasses.replace(system, stop_time=min(system.stop_time, T_RUN))
            ssp = pack_system(ssd, tmp / f"{ssd.stem}.ssp")
            row = {"shockfmu gs": conf.run_master(system, "gauss-seidel"),
                   "shockfmu jacobi": conf.run_master(system, "jacobi"),
                   "libcosim": conf.run_libcosim(ssp, system, stop_time=system.stop_time)}
            if ECOS is not None:
                row["ecos"] = conf.run_ecos(ssp, system, ECOS, stop_time=system.stop_time)
            cache[ssd.stem] = row
        return cache[ssd.stem]

    return get


def _spread(row, importers, fig):
    return conf.relative_spread([row[k][fig] for k in importers if k in row])


def _readme_table():
    # The README shows the matrix (python tests/integration/conformance.py prints it).
    return conf.parse_table((conf.ROOT / "README.md").read_text(encoding="utf-8"))


# One test per system checks all it means, so that each system's row (its runs in every
# importer: 25 s for the full car) is computed once in whichever worker takes it; split
# over tests, the parallel workers each computed the rows of the tests they took.
@pytest.mark.parametrize("ssd", conf.SSD_FILES, ids=lambda p: p.stem)
def test_every_importer_and_algorithm_agrees_and_the_readme_shows_it(rows, ssd):
    row = rows(ssd)
    figures = [fig for fig in FIGURES if row["shockfmu gs"][fig] is not None]
    # Importers running Jacobi, within 1 %.
    for fig in figures:
        spread = _spread(row, conf.SAME_ALGORITHM, fig)
        assert spread <= SAME, f"{ssd.stem} {fig}: {[(k, row[k][fig]) for k in row]}"
    # Gauss-Seidel against Jacobi at the declared step, within 2 %.
    for fig in figures:
        spread = _spread(row, ("shockfmu gs", "shockfmu jacobi"), fig)
        assert spread <= ACROSS, f"{ssd.stem} {fig}: {[(k, row[k][fig]) for k in row]}"
    # The README's 4-digit numbers of this system are what the importers give now.
    for (stem, fig), cells in _readme_table().items():
        if stem != ssd.stem:
            continue
        for importer, value in cells.items():
            if importer not in row:
                continue  # ecos not runnable here
            assert float(f"{row[importer][fig]:.4g}") == pytest.approx(value, rel=1e-9), (
                f"README conformance table, {stem} {fig} {importer}: shows {value}, now "
                f"{row[importer][fig]:.4g}; regenerate with python tests/integration/"
                "conformance.py")


@pytest.mark.parametrize("ssd", conf.SSD_FILES[:1], ids=lambda p: p.stem)
def test_ecos_runs_the_packed_archives(rows, ssd):
    if ECOS is None:
        pytest.skip(ECOS_WHY)
    assert "ecos" in rows(ssd)


def test_readme_table_shows_every_system():
    assert {s for s, _ in _readme_table()} == {p.stem for p in conf.SSD_FILES}
