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


def _default_sigint():
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.fixture
def start_command():
    """``start_command(args, **popen_kwargs)``: ``subprocess.Popen`` with SIGINT at its default.

    A shell starts a background job (``&``, ``nohup``) with SIGINT ignored, and a
    Python process started so keeps ignoring it, as it should. The tests that send
    SIGINT to a command start it with the default action restored, so that they hold
    however the suite itself was started. Output is piped as text unless told.
    """
    def start(args, **kwargs):
        kwargs.setdefault("stdout", subprocess.PIPE)
        kwargs.setdefault("stderr", subprocess.PIPE)
        kwargs.setdefault("text", True)
        return subprocess.Popen(args, preexec_fn=_default_sigint, **kwargs)
    return start
