"""Keep a process's imports of FMU slave code apart: one helper for every in-process host.

pythonfmu puts an FMU's ``resources`` directory on ``sys.path`` and imports
the slave module by name, so a module of that name already in
``sys.modules`` (from an earlier FMU, or from building this one) would be
used instead of the FMU's own copy, and modules imported from a directory
that is deleted afterwards linger. The builder, the in-process runners and
the co-simulation's FMU loader all need the same two operations:
:func:`forget_slave_module` before an FMU is instantiated and
:func:`forget_modules_under` when its directories go away.
"""

import contextlib
import os
import sys
from pathlib import Path


def forget_slave_module(unzipdir):
    """Drop the slave module an unpacked FMU will import from ``sys.modules``.

    Parameters
    ----------
    unzipdir : str or Path
        Directory the FMU was unpacked into (it holds ``resources/slavemodule.txt``).

    Returns
    -------
    str or None
        The module name that was forgotten, ``None`` when the FMU names none
        (not a pythonfmu FMU).
    """
    with contextlib.suppress(OSError):
        module = (Path(unzipdir) / "resources" / "slavemodule.txt").read_text().strip()
        if module:
            sys.modules.pop(module, None)
            return module
    return None


def forget_modules_under(directories):
    """Drop every module imported from a file under ``directories`` from ``sys.modules``.

    Parameters
    ----------
    directories : iterable of str or Path
        Directories (an FMU's unpacked tree, a build's staging area).

    Returns
    -------
    list of str
        Names of the modules forgotten.

    Examples
    --------
    >>> import tempfile, types
    >>> d = os.path.join(tempfile.gettempdir(), "no-such-folder")
    >>> m = types.ModuleType("probe_module"); m.__file__ = os.path.join(d, "probe_module.py")
    >>> sys.modules["probe_module"] = m
    >>> forget_modules_under([d]), "probe_module" in sys.modules
    (['probe_module'], False)
    """
    roots = tuple(os.path.realpath(d) + os.sep for d in directories)
    gone = []
    if not roots:
        return gone
    for name, mod in list(sys.modules.items()):
        f = getattr(mod, "__file__", None)
        if f and os.path.realpath(f).startswith(roots):
            del sys.modules[name]
            gone.append(name)
    return gone
