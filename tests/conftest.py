"""Fixtures shared by the test folders."""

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
