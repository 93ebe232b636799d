"""One of each: a service of a robot lives once on the bus.

Before it declares anything, a node looks for another live instance of its service (its
liveliness tokens, asked of the bus and as heard); one that does not go within a grace period is
either refused (AlreadyRunning, naming its host and pid) or, with ``--replace``, asked to stop
through its stop queryable and waited for. Tools (recorders) may run side by side.
"""

from __future__ import annotations

import os
import socket
import time

from roboinfant.messages import topics
from roboinfant.runtime.liveliness import token_where
from roboinfant.runtime.node_protocol import ClaimingNode


class AlreadyRunning(ConnectionError):
    """Another instance of this service of this robot is alive on the bus."""


def gone_here(where: tuple[str, int]) -> bool:
    """An instance on this host whose process no longer exists: dead, even while its token
    lingers on the bus (a kill -9 under load)."""
    host, pid = where
    if host != socket.gethostname():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:  # another user's: it exists
        return False
    return False


def others(node: ClaimingNode) -> list[tuple[str, int]]:
    """(host, pid) of every other live instance of this service of this robot (asked of
    the bus, and as the node's liveliness watcher has heard of them); one on this host whose
    process is gone does not count."""
    assert node.session is not None
    found = [w for w in (token_where(k) for k in node.watch_liveliness().keys_of(node.service))
             if w is not None and w != node.where]
    for reply in node.session.liveliness().get(
            topics.liveliness_key(node.service, node.robot) + "/**", timeout=2.0):
        if reply.ok is not None:
            where = token_where(str(reply.ok.key_expr))
            if where is not None and where != node.where and where not in found:
                found.append(where)
    return [w for w in found if not gone_here(w)]


def claim(node: ClaimingNode, replace: bool = False, grace: float = 3.0) -> None:
    """One service of a robot lives once on the bus; call before declaring anything. If
    another instance is alive (and has not gone within ``grace`` s, as a crashed one being
    restarted does), raise AlreadyRunning naming it, or with ``replace`` ask it to stop and
    wait until it has. Tools (recorders) may run side by side."""
    assert node.session is not None
    if node.service not in topics.services():
        return
    deadline = time.monotonic() + grace
    alive = others(node)
    # a new session's first look-ups can come back empty: look again until the bus's tokens
    # have come in (one not this instance's own is heard), or for 1 s on an empty bus
    mine = "/{}/{}/".format(*node.where)
    look_until = time.monotonic() + 1.0
    while not alive and time.monotonic() < look_until:
        if any(mine not in key for key in set(node.watch_liveliness().heard)):
            alive = others(node)  # the bus has answered: this look is complete
            break
        time.sleep(0.01)
        alive = others(node)
    while alive and time.monotonic() < deadline and not replace:
        time.sleep(0.1)  # a restart: the crashed one's token is about to go
        alive = others(node)
    if alive and not replace:
        host, pid = alive[0]
        raise AlreadyRunning(f"{node.service} of robot {node.robot} is already alive on host "
                             f"{host} (pid {pid}); stop it, or start this one with --replace")
    for where in alive:
        node.log.info("replacing %s on host %s (pid %d)", node.service, *where)
        for _ in node.session.get(topics.stop_key(node.service, node.robot, where),
                                  timeout=2.0):
            pass
    deadline = time.monotonic() + 5.0
    while alive and time.monotonic() < deadline:
        time.sleep(0.05)
        alive = others(node)
    if alive:
        raise AlreadyRunning(f"{node.service} on host {alive[0][0]} (pid {alive[0][1]}) "
                             "did not stop when asked to")
