"""What every command that writes an output folder shares: one writer, whole files, signals.

* :class:`OutputLock`: one command per output folder. A second ``shockfmu cosim``,
  ``sweep`` or ``identify`` on the same ``--out`` stops with a message that names the
  folder and the process holding it, before it writes anything, instead of mixing its
  files with the first one's. The lock is an ``flock`` on a file in the folder
  (``msvcrt.locking`` on Windows), so the operating system drops it when the process
  ends, however it ends: a run killed with SIGKILL leaves nothing to clean up.
* :func:`replaced_atomically`: a file is written under a temporary name in its folder
  and renamed when complete, so a reader never sees half of it and an interrupted
  write leaves the previous file.
* :func:`sigterm_as_interrupt`: SIGTERM (a batch scheduler's time limit, ``kill``)
  takes the command's Ctrl-C path, once, and the exit status says which came.

Examples
--------
>>> import tempfile
>>> scratch = tempfile.TemporaryDirectory()
>>> folder = scratch.name
>>> with OutputLock(folder, holder="shockfmu sweep"):
...     try:
...         OutputLock(folder, holder="shockfmu sweep")
...     except ShockFMUError as exc:
...         print(str(exc).split(": ", 1)[1].split(" (pid")[0])
another shockfmu sweep
>>> OutputLock(folder, holder="shockfmu sweep").release()  # free again
>>> target = Path(folder) / "a.txt"
>>> with replaced_atomically(target) as tmp:
...     _ = tmp.write_text("complete")
>>> target.read_text(), sorted(p.name for p in Path(folder).iterdir() if p.suffix == ".tmp")
('complete', [])
>>> scratch.cleanup()
"""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
import threading
from pathlib import Path

from shockfmu.errors import ShockFMUError

__all__ = ["Interruption", "OutputLock", "replaced_atomically", "sigterm_as_interrupt",
           "temp_path"]


def temp_path(path):
    """A new empty temporary file next to ``path`` (same folder, so renaming it is atomic).

    Parameters
    ----------
    path : pathlib.Path
        The file it stands in for.

    Returns
    -------
    pathlib.Path
        ``.NAME.XXXX.tmp`` in the same folder, with the permissions a new file gets
        (``mkstemp`` makes it private; the result it becomes is not).
    """
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
    finally:
        os.close(fd)
    return Path(tmp)


@contextlib.contextmanager
def replaced_atomically(path):
    """Write ``path`` through a temporary file renamed onto it when the block succeeds.

    Parameters
    ----------
    path : path-like
        The file to write (its folder must exist).

    Yields
    ------
    pathlib.Path
        The temporary file to write. When the block raises, it is removed and
        ``path`` keeps what it had.
    """
    path = Path(path)
    tmp = temp_path(path)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


class Interruption:
    """Which signal interrupted a command, as :func:`sigterm_as_interrupt` saw it.

    Examples
    --------
    >>> Interruption().status, Interruption(signal.SIGTERM).status
    (130, 143)
    """

    def __init__(self, signum=None):
        self.signum = signum

    @property
    def status(self):
        """Exit status of the interrupted command: ``128 + signum``, 130 (SIGINT) by default."""
        return 128 + int(self.signum if self.signum is not None else signal.SIGINT)


@contextlib.contextmanager
def sigterm_as_interrupt():
    """SIGTERM raises ``KeyboardInterrupt`` (once) inside the block, as Ctrl-C does.

    A second SIGTERM is ignored, so the command's cleanup after the first one
    (merging, closing, removing temporary files) runs to its end. In a thread
    other than the main one (where signals cannot be handled), or when the
    process was started with SIGTERM ignored, nothing changes.

    Yields
    ------
    Interruption
        Its ``status`` is the exit status of a command that the block's
        ``KeyboardInterrupt`` ended: 143 after SIGTERM, else 130 (Ctrl-C).
    """
    caught = Interruption()

    def handler(signum, frame):
        if caught.signum is None:
            caught.signum = int(signum)
            raise KeyboardInterrupt

    old = None
    if (threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGTERM) is not signal.SIG_IGN):
        old = signal.signal(signal.SIGTERM, handler)
    try:
        yield caught
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)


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
