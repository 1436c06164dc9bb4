"""One writer per output folder: an advisory lock that ``shockfmu cosim`` and ``shockfmu sweep`` take.

A second command on the same ``--out`` stops with a message that names the
folder and the process holding it, before it writes anything, instead of
mixing its files with the first one's. The lock is an ``flock`` on a file in
the folder (``msvcrt.locking`` on Windows), so the operating system drops it when
the process ends, however it ends: a run killed with SIGKILL leaves nothing to
clean up.

Examples
--------
>>> import tempfile
>>> folder = tempfile.mkdtemp()
>>> with OutputLock(folder, holder="shockfmu sweep"):
...     try:
...         OutputLock(folder, holder="shockfmu sweep")
...     except ShockFMUError as exc:
...         print(str(exc).split(": ", 1)[1].split(" (pid")[0])
another shockfmu sweep
>>> OutputLock(folder, holder="shockfmu sweep").release()  # free again
"""

from __future__ import annotations

import os
from pathlib import Path

from shockfmu.errors import ShockFMUError

__all__ = ["OutputLock"]


class OutputLock:
    """Exclusive use of an output folder by one command (an advisory lock on a file in it).

    Parameters
    ----------
    folder : path-like
        The output folder (created when missing).
    holder : str
        What holds the lock, as the refusal names it (``"shockfmu cosim run"``,
        ``"shockfmu sweep"``); its last word after ``shockfmu`` names the lock
        file, ``.shockfmu-cosim.lock`` or ``.shockfmu-sweep.lock``.

    Raises
    ------
    ShockFMUError
        When ``folder`` is a file, cannot be created or written, or another
        command holds it.
    """

    def __init__(self, folder, holder="shockfmu cosim run"):
        self.folder = Path(folder)
        self._fd = None
        f = self.folder
        if f.exists() and not f.is_dir():
            raise ShockFMUError(f"--out {f}: is a file, not a folder")
        try:
            f.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ShockFMUError(f"--out {f}: cannot create the folder ({exc.strerror})") from None
        command = holder.split()[1] if holder.startswith("shockfmu ") else "out"
        path = f / f".shockfmu-{command}.lock"
        try:
            self._fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise ShockFMUError(f"--out {f}: the folder is not writable ({exc.strerror})") \
                from None
        if not self._lock():
            try:
                os.lseek(self._fd, 0, os.SEEK_SET)
                pid = os.read(self._fd, 64).decode("ascii", "replace").strip()
            except OSError:
                pid = ""
            os.close(self._fd)
            self._fd = None
            who = f" (pid {pid})" if pid.isdigit() else ""
            raise ShockFMUError(
                f"--out {f}: another {holder}{who} is writing to this folder; "
                "wait for it to finish or choose another --out")
        os.ftruncate(self._fd, 0)
        os.lseek(self._fd, 0, os.SEEK_SET)
        os.write(self._fd, str(os.getpid()).encode("ascii"))
        probe = f / f".write-test-{os.getpid()}"
        try:
            probe.write_bytes(b"")
            probe.unlink()
        except OSError as exc:
            self.release()
            raise ShockFMUError(f"--out {f}: the folder is not writable ({exc.strerror})") \
                from None

    def _lock(self):
        try:
            import fcntl
        except ImportError:  # Windows
            import msvcrt

            try:
                msvcrt.locking(self._fd, msvcrt.LK_NBLCK, 1)
            except OSError:
                return False
            return True
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            return False
        return True

    def release(self):
        """Give the folder free (the lock file stays; it is empty of meaning without a lock)."""
        if self._fd is not None:
            try:
                os.ftruncate(self._fd, 0)
            except OSError:
                pass
            os.close(self._fd)  # closing the descriptor drops the lock
            self._fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()
