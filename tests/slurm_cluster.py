"""A one-node Slurm cluster on localhost, for tests/test_slurm.py (and by hand:
``python tests/slurm_cluster.py`` starts one, prints how to use it and stops it on Enter).

``start_cluster(tmp)`` writes ``slurm.conf`` (this machine as the only node, with its real
cores and memory from ``slurmd -C``), starts ``munged`` (with its own key and socket in
`tmp`), ``slurmctld -D`` and ``slurmd -D`` in the background, each in its own process group,
and waits (with a timeout) until ``sinfo`` shows the node idle. ``Cluster.stop()`` kills the
three process groups; ``Cluster.logs()`` returns the daemons' log tails (printed when a test
fails). No systemd, no cgroups (proctrack/linuxproc, task/none), no accounting database:
``JobCompType=jobcomp/filetxt`` writes one line per finished job to ``jobcomp.txt``.

``cannot_run()`` says why a cluster cannot be started here (not root, a missing binary), or
returns None."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

BINARIES = ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo", "scontrol", "scancel")
#: The environment variable that turns the skip into a failure (.ci/run exports it).
REQUIRE_ENV = "FB_REQUIRE_SLURM"


def cannot_run() -> str | None:
    """Why a one-node cluster cannot run on this machine (None: it can)."""
    if os.name != "posix" or os.geteuid() != 0:
        return "not root (the Slurm daemons run as root here; `sudo make sysdeps` installs Slurm)"
    missing = [b for b in BINARIES if shutil.which(b) is None]
    if missing:
        return (
            f"Slurm is not installed ({', '.join(missing)} missing; Debian: apt-get install slurmctld slurmd "
            "slurm-client munge, or `sudo make sysdeps`)"
        )
    return None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def node_line() -> tuple[str, str]:
    """(node name, `slurmd -C`'s NodeName=... line: this machine's real CPUs, sockets, cores and
    memory)."""
    out = subprocess.run(["slurmd", "-C"], capture_output=True, text=True, timeout=30, check=True).stdout
    line = next(x for x in out.splitlines() if x.startswith("NodeName="))
    name = line.split()[0].split("=", 1)[1]
    return name, line


CONF = """\
# A one-node cluster on localhost for tests/test_slurm.py (written by tests/slurm_cluster.py)
ClusterName=fbtest
SlurmctldHost={node}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
# cred_expire: how long a job credential lives, and how long a requeued job waits before it may
# start again (default 120 s; 10 here keeps the requeue test short)
AuthInfo=socket={dir}/munge/munge.socket.2,cred_expire=10
StateSaveLocation={dir}/state
SlurmdSpoolDir={dir}/spool
SlurmctldPidFile={dir}/slurmctld.pid
SlurmdPidFile={dir}/slurmd.pid
SlurmctldLogFile={dir}/slurmctld.log
SlurmdLogFile={dir}/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc={dir}/jobcomp.txt
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
# a time limit is a time limit: no grace, a short wait between SIGTERM and SIGKILL
OverTimeLimit=0
KillWait=2
InactiveLimit=0
MinJobAge=600
SlurmdTimeout=60
MessageTimeout=10
{node_line} NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=debug Nodes={node} Default=YES MaxTime=INFINITE State=UP
"""


@dataclass
class Cluster:
    dir: Path
    conf: Path
    node: str
    procs: dict = field(default_factory=dict)  # name -> Popen

    @property
    def env(self) -> dict:
        """The environment for client commands and for subprocesses that call sbatch."""
        return {**os.environ, "SLURM_CONF": str(self.conf)}

    def run(self, *cmd, timeout: float = 30, check: bool = True) -> subprocess.CompletedProcess:
        return subprocess.run(list(cmd), env=self.env, capture_output=True, text=True, timeout=timeout, check=check)

    def logs(self, lines: int = 40) -> str:
        out = []
        for name in ("munged.log", "slurmctld.log", "slurmd.log", "munged.out", "slurmctld.out", "slurmd.out"):
            p = self.dir / name
            if p.is_file():
                tail = p.read_text(errors="replace").splitlines()[-lines:]
                out.append(f"--- {p} (last {len(tail)} lines)\n" + "\n".join(tail))
        return "\n".join(out)

    def stop(self) -> None:
        """Cancel every job left (and wait a little for their steps to end), kill slurmd,
        slurmctld and munged (their whole process groups), then any process still running
        with this cluster's SLURM_CONF (a job step slurmd left behind: slurmstepd detaches)."""
        ctld = self.procs.get("slurmctld")
        if ctld is not None and ctld.poll() is None:
            try:
                ids = self.run("squeue", "-h", "-o", "%A", check=False, timeout=10).stdout.split()
                if ids:
                    self.run("scancel", *sorted(set(ids)), check=False, timeout=10)
                    deadline = time.monotonic() + 20
                    while (
                        time.monotonic() < deadline and self.run("squeue", "-h", check=False, timeout=10).stdout.strip()
                    ):
                        time.sleep(0.5)
            except (subprocess.SubprocessError, OSError):
                pass
        for name in ("slurmd", "slurmctld", "munged"):
            proc = self.procs.get(name)
            if proc is None:
                continue
            for sig in (signal.SIGTERM, signal.SIGKILL):
                try:
                    os.killpg(proc.pid, sig)
                except ProcessLookupError:
                    break
                try:
                    proc.wait(timeout=5)
                    break
                except subprocess.TimeoutExpired:
                    continue
        for pid in self.leftovers():
            try:
                os.kill(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass

    def leftovers(self) -> list[int]:
        """Processes (other than this one) whose environment names this cluster's slurm.conf."""
        mark = f"SLURM_CONF={self.conf}".encode()
        out = []
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit() or int(entry.name) == os.getpid():
                continue
            try:
                if mark in (entry / "environ").read_bytes().split(b"\0"):
                    out.append(int(entry.name))
            except OSError:
                continue
        return out


def _start(cluster: Cluster, name: str, cmd: list[str]) -> None:
    out = open(cluster.dir / f"{name}.out", "wb")
    cluster.procs[name] = subprocess.Popen(
        cmd, stdout=out, stderr=subprocess.STDOUT, env=cluster.env, start_new_session=True
    )
    out.close()


def _wait(what: str, cond, cluster: Cluster, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for name, proc in cluster.procs.items():
            if proc.poll() is not None:
                raise RuntimeError(
                    f"{name} exited with code {proc.returncode} while waiting for {what}\n" + cluster.logs()
                )
        try:
            if cond():
                return
        except (subprocess.SubprocessError, OSError):
            pass
        time.sleep(0.3)
    raise RuntimeError(f"timed out after {timeout:.0f} s waiting for {what}\n" + cluster.logs())


def start_cluster(tmp, timeout: float = 60) -> Cluster:
    """Write the configuration and start munged, slurmctld and slurmd under `tmp`; return once
    `sinfo` shows the node idle (the caller stops it: Cluster.stop, also on failure)."""
    tmp = Path(tmp)
    tmp.mkdir(parents=True, exist_ok=True)
    os.chmod(tmp, 0o755)
    for sub in ("munge", "state", "spool"):
        (tmp / sub).mkdir(exist_ok=True)
    os.chmod(tmp / "munge", 0o700)
    key = tmp / "munge" / "munge.key"
    key.write_bytes(os.urandom(1024))
    os.chmod(key, 0o400)
    node, line = node_line()
    conf = tmp / "slurm.conf"
    conf.write_text(CONF.format(node=node, node_line=line, dir=tmp, ctld_port=_free_port(), slurmd_port=_free_port()))
    cluster = Cluster(tmp, conf, node)
    try:
        sock = tmp / "munge" / "munge.socket.2"
        _start(
            cluster,
            "munged",
            [
                "munged",
                "-F",
                "--force",
                f"--socket={sock}",
                f"--key-file={key}",
                f"--log-file={tmp / 'munged.log'}",
                f"--pid-file={tmp / 'munge' / 'munged.pid'}",
                f"--seed-file={tmp / 'munge' / 'munged.seed'}",
            ],
        )
        _wait("munged's socket", sock.exists, cluster, timeout)
        _start(cluster, "slurmctld", ["slurmctld", "-D", "-f", str(conf)])
        _wait(
            "slurmctld", lambda: cluster.run("scontrol", "ping", check=False).stdout.count("UP") > 0, cluster, timeout
        )
        _start(cluster, "slurmd", ["slurmd", "-D", "-f", str(conf), "-N", node])
        _wait(
            "the node to be idle in sinfo",
            lambda: cluster.run("sinfo", "-h", "-N", "-o", "%T", check=False).stdout.strip() == "idle",
            cluster,
            timeout,
        )
    except BaseException:
        cluster.stop()
        raise
    return cluster


if __name__ == "__main__":
    import sys
    import tempfile

    why = cannot_run()
    if why:
        sys.exit(f"cannot start a cluster: {why}")
    with tempfile.TemporaryDirectory(prefix="fb-slurm-") as d:
        c = start_cluster(d)
        try:
            print(f"cluster up: export SLURM_CONF={c.conf}")
            print(c.run("sinfo").stdout)
            input("Enter stops it: ")
        finally:
            c.stop()
