"""Fixtures shared by the test folders."""

import signal
import subprocess
import time

import pytest


@pytest.fixture
def wait_until():
    """``wait_until(proc, ready, what, timeout=300)``: poll ``ready()`` while ``proc`` runs.

    Fails the test (killing ``proc`` on a timeout) when ``proc`` ends first or
    ``ready()`` is not true within ``timeout`` seconds; ``what`` names the awaited
    moment in the message.
    """
    def wait(proc, ready, what, timeout=300.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if ready():
                return
            if proc.poll() is not None:
                pytest.fail(f"the process ended before {what}: {proc.communicate()}")
            time.sleep(0.05)
        proc.kill()
        pytest.fail(f"not within {timeout:g} s: {what}")
    return wait


@pytest.fixture
def start_command():
    """``start_command(args, sigint=SIG_DFL, **popen_kwargs)``: ``subprocess.Popen`` with
    SIGINT's action in the child set to ``sigint``.

    A shell starts a background job (``&``, ``nohup``) with SIGINT ignored, and a
    Python process started so keeps ignoring it, as it should. The tests that send
    SIGINT to a command start it with the default action, so that they hold however
    the suite itself was started (``SIG_IGN`` starts it as such a job). Output is
    piped as text unless told.

    The action is set in this process around the start, not in the child before its
    ``exec`` (``preexec_fn`` can deadlock a child forked from a process with
    threads, as a pytest-xdist worker is): an ignored signal stays ignored across
    ``exec``, a handled one is at its default there.
    """
    def start(args, sigint=signal.SIG_DFL, **kwargs):
        kwargs.setdefault("stdout", subprocess.PIPE)
        kwargs.setdefault("stderr", subprocess.PIPE)
        kwargs.setdefault("text", True)
        here = signal.SIG_IGN if sigint == signal.SIG_IGN else signal.default_int_handler
        old = signal.signal(signal.SIGINT, here)
        try:
            return subprocess.Popen(args, **kwargs)
        finally:
            signal.signal(signal.SIGINT, old)
    return start
