"""Network namespaces for multi-host tests and benchmarks: hosts A, B, C joined by veth links,
addresses the caller's own, each host with a /dev/shm of its own, all removed at exit (needs
root)."""

import os
import subprocess

from tests.integration.harness import Up, own_mounts

NET = "10.201"  # addresses exist only on the test's own veth links
ROOT_IP, A_ROOT, A_B, B_IP, A_C, C_IP = (f"{NET}.0.1", f"{NET}.0.2", f"{NET}.1.1",
                                         f"{NET}.1.2", f"{NET}.2.1", f"{NET}.2.2")
PORT = 7447


def sh(*argv: str) -> None:
    subprocess.run(argv, check=True, capture_output=True, timeout=20)


class Hosts:
    """Namespaces A, B, C; links root-A, A-B, A-C with their addresses; removed at exit."""

    def __init__(self) -> None:
        tag = os.getpid() % 100000
        self.ns = {h: f"ri{tag}{h}" for h in "abc"}
        self.ifs = {k: f"ri{tag}{k}" for k in ("r0", "ra", "ab", "ba", "ac", "ca")}

    def run(self, host: str) -> tuple[str, ...]:
        """The prefix that runs a command on ``host``: in its network namespace, with a
        /dev/shm of its own as a machine has (so shared memory stops at the host's edge and
        zenoh sends the bytes over the links)."""
        return ("ip", "netns", "exec", self.ns[host],
                *own_mounts("mount -t tmpfs -o size=256m tmpfs /dev/shm"))

    def __enter__(self) -> "Hosts":
        try:
            for ns in self.ns.values():
                sh("ip", "netns", "add", ns)
                sh("ip", "-n", ns, "link", "set", "lo", "up")
            i = self.ifs
            self._pair(i["r0"], None, ROOT_IP, i["ra"], "a", A_ROOT)
            self._pair(i["ab"], "a", A_B, i["ba"], "b", B_IP)
            self._pair(i["ac"], "a", A_C, i["ca"], "c", C_IP)
        except BaseException:
            self.__exit__()
            raise
        return self

    def _pair(self, left: str, lns: str | None, lip: str, right: str, rns: str,
              rip: str) -> None:
        sh("ip", "link", "add", left, "type", "veth", "peer", "name", right)
        for dev, ns, ip in ((left, lns, lip), (right, rns, rip)):
            if ns is not None:
                sh("ip", "link", "set", dev, "netns", self.ns[ns])
            where = ("-n", self.ns[ns]) if ns is not None else ()
            sh("ip", *where, "addr", "add", f"{ip}/24", "dev", dev)
            sh("ip", *where, "link", "set", dev, "up")

    def link(self, host: str, dev: str, state: str) -> None:
        sh("ip", "-n", self.ns[host], "link", "set", self.ifs[dev], state)

    def left_running(self) -> list[str]:
        out = []
        for ns in self.ns.values():
            r = subprocess.run(["ip", "netns", "pids", ns], capture_output=True, text=True)
            out += r.stdout.split()
        return out

    def __exit__(self, *exc: object) -> None:
        subprocess.run(["ip", "link", "del", self.ifs["r0"]], capture_output=True)
        for ns in self.ns.values():
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)


def graph_file(path, certs: str = "", router: str = f"tls/{A_B}:{PORT}") -> str:
    """Babyhood split over A (router, world_sim, motor, arbiter), B (tracker), C (learner);
    ``certs``: the certificate directory (empty: a plain bus)."""
    secured = f'certs = "{certs}"\n' if certs else ""
    path.write_text(f"""name = "babyhood-abc"
clock = "lockstep"
[bus]
router = "{router}"
router_host = "a"
{secured}[services.world_sim]
host = "a"
args = ["--env", "empty"]
[services.motor]
host = "a"
[services.arbiter]
host = "a"
args = ["--priority", "babble"]
[services.tracker]
host = "b"
[services.learner]
host = "c"
args = ["--mode", "babble", "--hold", "15"]
""")
    return str(path)


def three(net: Hosts, g: str, *a_args: str) -> Up:
    """Host A's `up` (the router, on every address of A), reached from the root namespace."""
    a = Up(g, "--host", "a", *a_args, listen=f"tls/0.0.0.0:{PORT}", prefix=net.run("a"))
    a.endpoint = f"tls/{A_ROOT}:{PORT}"  # where this test (the root namespace) reaches it
    a.certs = os.path.dirname(g) + "/certs"
    return a
