"""The thesis number by number: rows, calibrations, figures (``shockfmu reproduce``).

:mod:`shockfmu.validation.rows` computes every row from the physics cores;
:mod:`shockfmu.validation.figures` draws the side-by-side figures;
:mod:`shockfmu.reproduce` writes ``docs/validation.md`` and ``docs/validation.json``.
"""
