"""One of each: which other instances of a service count as alive."""

import os
import socket
import subprocess
import sys

from roboinfant.runtime.claim import gone_here


def test_an_instance_whose_process_is_gone_from_this_host_is_not_waited_for():
    """One of each: a token that outlives its process on this host (a kill -9 under load) names
    a dead instance; one elsewhere, or a living process here, is taken at its word."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()  # reaped: its pid names no process now
    here = socket.gethostname()
    assert gone_here((here, child.pid))
    assert not gone_here((here, os.getpid()))
    assert not gone_here((here + "-elsewhere", child.pid))
