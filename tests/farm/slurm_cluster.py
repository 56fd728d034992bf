#!/usr/bin/env python3
"""A throw-away single-node Slurm cluster on loopback, for integration tests.

    from slurm_cluster import SlurmCluster, SlurmUnavailable
    with SlurmCluster() as cluster:
        subprocess.run(["sbatch", "--wait", "job.sh"], env=cluster.env, check=True)

The cluster (munged, slurmctld, slurmd) lives in a temporary folder with its own slurm.conf,
munge key and socket, state, spool, pid and log files, and listens on 127.0.0.1 only (on all
addresses where the host name does not resolve to 127.x: see loopback_only_possible), on ports
picked free, so several can run side by side. Nothing is read from or written to /etc. Stopping
it cancels every job, waits for the queue to empty, stops the daemons by their pids, kills any
job step left and ends the client commands run with its environment (sbatch --wait ...; both by
pid, found in /proc through this cluster's SLURM_CONF) and removes the folder (kept when
SLURM_CLUSTER_KEEP=1). It stops on leaving the `with` block (an exception or
KeyboardInterrupt included), at interpreter exit, on SIGTERM/SIGINT, and, when the test process
is killed outright (SIGKILL, a CTest timeout), through a watchdog process that outlives it.

`python3 slurm_cluster.py --self-check` starts a cluster, runs job arrays and dependencies
through it and checks that stopping leaves nothing; exit 0 on success, 77 when Slurm is not
installed (or the machine has no network: SlurmUnavailable), 1 on failure (with the daemons'
logs). docs/farm.md ("The test cluster") says why
each setting is there; /work/shared/docs/slurm.md holds the facts measured on this machine kind.
"""

import atexit
import os
import pwd
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import uuid

__all__ = ["SlurmCluster", "SlurmUnavailable", "SlurmClusterError"]

DAEMONS = ("munged", "slurmctld", "slurmd")
REQUIRED_PROGRAMS = ("slurmctld", "slurmd", "munged", "mungekey")
CLIENT_PROGRAMS = ("sbatch", "squeue", "scancel", "scontrol", "sinfo")
# Variables that steer the client commands (an outer allocation's SLURM_JOB_ID, SQUEUE_FORMAT,
# SBATCH_PARTITION ...): none of them may leak from the caller's environment into this cluster.
_CLIENT_ENV_PREFIXES = ("SLURM_", "SBATCH_", "SALLOC_", "SRUN_", "SQUEUE_", "SINFO_", "SCANCEL_",
                        "SCONTROL_", "SACCT_", "SPRIO_", "SSHARE_", "SSTAT_", "SACCTMGR_")
_SBIN = ("/usr/sbin", "/sbin", "/usr/local/sbin")
# AF_UNIX paths are limited to 108 bytes; slurmstepd puts "<node>_<job>.<step>" sockets in the
# spool folder, munged its socket in the munge folder. Longer folders move these to /tmp.
_MAX_SOCKET_FOLDER = 64


class SlurmUnavailable(RuntimeError):
    """Slurm or munge is not installed here (the message says what is missing)."""


class SlurmClusterError(RuntimeError):
    """The cluster did not start (or a daemon died); the message carries the daemons' logs."""


def _which(name):
    path = os.environ.get("PATH", os.defpath) + os.pathsep + os.pathsep.join(_SBIN)
    return shutil.which(name, path=path)


def find_programs():
    """Paths of the daemons and client commands; raises SlurmUnavailable naming what is missing."""
    programs = {name: _which(name) for name in REQUIRED_PROGRAMS + CLIENT_PROGRAMS}
    missing = [name for name, path in programs.items() if not path]
    if missing:
        raise SlurmUnavailable(
            "not installed: %s (Debian: apt-get install --no-install-recommends slurm-wlm munge)"
            % " ".join(missing))
    return programs


def loopback_only_possible():
    """Whether the daemons can listen on 127.0.0.1 alone (CommunicationParameters=
    NoCtldInAddrAny,NoInAddrAny). With those, slurmctld, slurmd and srun bind to the address of
    the machine's host name, not to SlurmctldHost's or NodeAddr's: that works where the host
    name resolves to 127.x (as on the development VM) and nowhere else (a Docker container's
    host name resolves to its eth0 address, and the clients, connecting to 127.0.0.1, are then
    refused). Elsewhere the daemons listen on all addresses, still reached through 127.0.0.1.
    Raises SlurmUnavailable where loopback is the only IPv4 interface (a container run with
    --network=none): Slurm 22.05 resolves even "127.0.0.1" with AI_ADDRCONFIG, which then fails.
    """
    try:
        socket.getaddrinfo("127.0.0.1", None, socket.AF_INET, socket.SOCK_STREAM, 0,
                           socket.AI_ADDRCONFIG)
    except socket.gaierror:
        raise SlurmUnavailable(
            "no IPv4 address but loopback's is configured (a container without a network?): "
            "Slurm resolves 127.0.0.1 with AI_ADDRCONFIG, which then fails, and cannot connect"
        ) from None
    try:
        infos = socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET,
                                   socket.SOCK_STREAM, 0, socket.AI_ADDRCONFIG)
    except (socket.gaierror, UnicodeError):
        return False
    addresses = {info[4][0] for info in infos}
    return bool(addresses) and all(a.startswith("127.") for a in addresses)


# ---------------------------------------------------------------------------------------------
# /proc helpers (no psutil in a clean CI container)

def _proc_stat(pid):
    """(state, ppid, start time in ticks) of a process, or None when it is gone."""
    try:
        with open("/proc/%d/stat" % pid, "rb") as f:
            data = f.read().decode("latin-1")
    except OSError:
        return None
    # The command name is in parentheses and may hold blanks or parentheses itself.
    fields = data[data.rfind(")") + 2:].split()
    try:
        return fields[0], int(fields[1]), int(fields[19])
    except (IndexError, ValueError):
        return None


def _proc_environ(pid):
    try:
        with open("/proc/%d/environ" % pid, "rb") as f:
            data = f.read()
    except OSError:
        return {}
    env = {}
    for item in data.split(b"\0"):
        key, sep, value = item.partition(b"=")
        if sep:
            env[key.decode("latin-1")] = value.decode("latin-1")
    return env


def _proc_cmdline(pid):
    try:
        with open("/proc/%d/cmdline" % pid, "rb") as f:
            return f.read().replace(b"\0", b" ").decode("latin-1").strip()
    except OSError:
        return ""


def _proc_comm(pid):
    try:
        with open("/proc/%d/comm" % pid, "rb") as f:
            return f.read().decode("latin-1").strip()
    except OSError:
        return ""


def _all_pids():
    pids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            pids.append(int(entry))
    return pids


def _alive(pid, start_time=None):
    """True while pid runs (a zombie counts as gone) and is still the process started then."""
    stat = _proc_stat(pid)
    if stat is None or stat[0] in ("Z", "X"):
        return False
    return start_time is None or stat[2] == start_time


def _listeners():
    """{port: set of local addresses, as /proc/net/tcp* writes them} of the TCP sockets in
    LISTEN state on this machine ("0100007F" is 127.0.0.1, "00000000" is 0.0.0.0)."""
    ports = {}
    for name in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            with open(name) as f:
                lines = f.readlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if len(fields) > 3 and fields[3] == "0A":
                address, _, port = fields[1].rpartition(":")
                ports.setdefault(int(port, 16), set()).add(address)
    return ports


def _reserve_port():
    """A socket bound to a free loopback port (kept open until the daemons have bound it, so a
    second cluster started at the same moment cannot be handed the same port)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind(("127.0.0.1", 0))
    return sock


def _tail(path, lines=40):
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(0, size - 64 * 1024))
            text = f.read().decode("utf-8", "replace")
    except OSError as error:
        return "(%s)" % error.strerror
    return "\n".join(text.splitlines()[-lines:]) or "(empty)"


class _Daemon:
    """One daemon: its pid and start time (to tell it from a later process with the same pid),
    and the Popen object when this process started it (then it is reaped here)."""

    def __init__(self, name, pid, popen=None):
        self.name = name
        self.pid = pid
        self.popen = popen
        stat = _proc_stat(pid)
        self.start_time = stat[2] if stat else None

    def alive(self):
        if self.popen is not None:
            return self.popen.poll() is None
        return _alive(self.pid, self.start_time)

    def signal(self, signum):
        if self.alive():
            try:
                os.kill(self.pid, signum)
            except OSError:
                pass


# ---------------------------------------------------------------------------------------------
# Every cluster started in this process, for the atexit and signal handlers.

_live_clusters = []
_live_lock = threading.RLock()
_stopping = [0]            # > 0 while some stop() runs: a signal then waits for it to finish
_pending_signals = []
_previous_handlers = {}
_handlers_installed = [False]


def _stop_all():
    with _live_lock:
        clusters = list(_live_clusters)
    for cluster in clusters:
        try:
            cluster.stop()
        except Exception as error:          # keep stopping the others
            sys.stderr.write("slurm_cluster: stopping %s failed: %s\n" % (cluster.folder, error))


def _on_signal(signum, frame):
    if _stopping[0]:
        # Do not break off a stop half way (that is how processes get left behind): note the
        # signal, stop() re-raises it once the cluster is down.
        _pending_signals.append(signum)
        return
    previous = _previous_handlers.get(signum, signal.SIG_DFL)
    if previous == signal.SIG_IGN:
        return
    if callable(previous) and previous is not signal.default_int_handler:
        _stop_all()
        previous(signum, frame)
        return
    # Unwind as Ctrl-C does, so `with` blocks and finally clauses run; atexit stops the rest.
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise SystemExit(128 + signum)


def _install_handlers():
    if not _handlers_installed[0]:
        _handlers_installed[0] = True
        atexit.register(_stop_all)
    if _previous_handlers or threading.current_thread() is not threading.main_thread():
        return                               # signal.signal only works in the main thread
    for signum in (signal.SIGTERM, signal.SIGINT):
        try:
            previous = signal.getsignal(signum)
            if previous is None:             # set from C: leave it alone
                continue
            _previous_handlers[signum] = previous
            signal.signal(signum, _on_signal)
        except (ValueError, OSError):
            pass


def _raise_pending_signal():
    if _stopping[0] or not _pending_signals:
        return
    signum = _pending_signals.pop(0)
    del _pending_signals[:]
    _on_signal(signum, None)


# ---------------------------------------------------------------------------------------------

class SlurmCluster:
    """A single-node Slurm cluster on 127.0.0.1 in a temporary folder (see the module's doc).

    workdir: the folder to make the temporary folder in (default: the system's temp folder).
    start_timeout: seconds to wait for slurmctld to answer and the node to be idle.
    extra_conf: lines appended to slurm.conf (e.g. "DependencyParameters=kill_invalid_depend").
    """

    def __init__(self, workdir=None, *, start_timeout=None, extra_conf="", start=True):
        self.programs = find_programs()      # raises SlurmUnavailable
        self.loopback_only = loopback_only_possible()   # so does a machine with no network
        self.workdir = workdir
        if start_timeout is None:
            start_timeout = float(os.environ.get("SLURM_CLUSTER_START_TIMEOUT", "60"))
        self.start_timeout = start_timeout
        self.extra_conf = extra_conf
        self.keep = os.environ.get("SLURM_CLUSTER_KEEP", "") not in ("", "0")
        self.folder = None
        self.short_folder = None             # sockets, when folder's path is too long for them
        self.conf = None
        self.env = None
        self.name = None
        self.ctld_port = None
        self.slurmd_port = None
        self.timings = {}
        self._daemons = {}
        self._watchdog_fd = None
        self._watchdog_pid = None
        self._started = False
        self._stopped = False
        if start:
            self.start()

    # -- context manager ----------------------------------------------------------------------
    def __enter__(self):
        if not self._started:
            self.start()
        return self

    def __exit__(self, exc_type, exc, tb):
        self.stop()
        return False

    def __repr__(self):
        return "SlurmCluster(%r, ports %s/%s)" % (self.folder, self.ctld_port, self.slurmd_port)

    # -- public helpers -----------------------------------------------------------------------
    def pids(self):
        """{daemon name: pid} of the daemons still running."""
        return {name: d.pid for name, d in self._daemons.items() if d.alive()}

    def run(self, args, check=True, timeout=60, **kwargs):
        """subprocess.run of a client command with this cluster's environment, output as text."""
        kwargs.setdefault("stdout", subprocess.PIPE)
        kwargs.setdefault("stderr", subprocess.PIPE)
        return subprocess.run(args, env=self.env, check=check, timeout=timeout,
                              universal_newlines=True, **kwargs)

    def logs(self, lines=40):
        """The tails of the daemons' logs (and their standard error), for a failure message."""
        if not self.folder:
            return "(no cluster folder)"
        parts = []
        files = dict(self._log_files())
        for name, path in files.items():
            if name.endswith(" stderr"):
                # Run with -D, slurmctld and slurmd write their log to stderr too: show stderr
                # only when the log file has nothing (a fatal error before it was opened).
                log = files.get(name[:-len(" stderr")])
                if not os.path.exists(path) or not os.path.getsize(path) or (
                        log and os.path.exists(log) and os.path.getsize(log)):
                    continue
            elif not os.path.exists(path):
                continue
            parts.append("----- %s (%s) -----\n%s" % (name, path, _tail(path, lines)))
        return "\n".join(parts) or "(no logs in %s)" % self.folder

    def leftover_processes(self):
        """[(pid, command line)] of every live process of this cluster: its daemons, slurmstepd
        and job processes whose environment holds this cluster's SLURM_CONF (or, for a job
        submitted with --export=NONE, its SLURM_CLUSTER_NAME)."""
        return _cluster_processes(self.conf, self.name, self._daemons.values())

    def client_processes(self):
        """[(pid, command line)] of the live processes run with this cluster's environment that
        are neither its daemons nor its jobs: the client commands (sbatch --wait polling, the
        program under test that started them), which stop() ends too."""
        return _client_processes(self.conf)

    # -- start --------------------------------------------------------------------------------
    def start(self):
        if self._started:
            return self
        _install_handlers()
        with _live_lock:
            _live_clusters.append(self)
        self._started = True
        t0 = time.monotonic()
        try:
            for attempt in range(3):
                try:
                    self._start_once(attempt)
                    break
                except _PortClash:
                    # Another program took a port between picking and binding: new ports.
                    self._stop_daemons(graceful=False)
                    if attempt == 2:
                        raise SlurmClusterError("slurmctld/slurmd could not bind their ports "
                                                "three times\n" + self.logs())
        except BaseException:
            self.stop()
            raise
        self.timings["start"] = time.monotonic() - t0
        return self

    def _start_once(self, attempt):
        if self.folder is None:
            self._make_folder()
        if attempt:
            # Keep the failed attempt's logs aside: the new daemons must not be judged by them.
            for name in ("slurmctld", "slurmd"):
                log = os.path.join(self.log_dir, name + ".log")
                if os.path.exists(log):
                    os.replace(log, "%s.attempt%d" % (log, attempt))
        ctld_sock, slurmd_sock = _reserve_port(), _reserve_port()
        try:
            self.ctld_port = ctld_sock.getsockname()[1]
            self.slurmd_port = slurmd_sock.getsockname()[1]
            self._write_conf()
            self._start_munged()
            self._spawn("slurmctld", [self.programs["slurmctld"], "-D", "-f", self.conf])
            self._spawn("slurmd", [self.programs["slurmd"], "-D", "-f", self.conf,
                                   "-N", "localhost"])
            self._wait_ready()
        finally:
            ctld_sock.close()
            slurmd_sock.close()

    def _make_folder(self):
        parent = self.workdir
        if parent is not None:
            os.makedirs(parent, exist_ok=True)
        self.folder = os.path.realpath(tempfile.mkdtemp(prefix="slurm-cluster-", dir=parent))
        sockets = self.folder
        if len(self.folder) > _MAX_SOCKET_FOLDER:
            self.short_folder = tempfile.mkdtemp(prefix="slurm-", dir="/tmp")
            os.chmod(self.short_folder, 0o755)
            sockets = self.short_folder
        # mkdtemp makes it 0700; munged refuses a socket folder others cannot enter, and the
        # job steps (run as the submitting user) read slurm.conf from here.
        os.chmod(self.folder, 0o755)
        self.name = "t" + uuid.uuid4().hex[:10]      # ClusterName: lowercase, unique
        self.conf = os.path.join(self.folder, "slurm.conf")
        self.munge_dir = os.path.join(sockets, "munge")
        self.spool_dir = os.path.join(sockets, "spool")
        self.state_dir = os.path.join(self.folder, "state")
        self.log_dir = os.path.join(self.folder, "log")
        self.run_dir = os.path.join(self.folder, "run")
        for path in (self.munge_dir, self.spool_dir, self.state_dir, self.log_dir, self.run_dir):
            os.makedirs(path, exist_ok=True)
            os.chmod(path, 0o755)
        self.munge_socket = os.path.join(self.munge_dir, "munge.sock")
        env = {k: v for k, v in os.environ.items() if not k.startswith(_CLIENT_ENV_PREFIXES)}
        env["SLURM_CONF"] = self.conf
        # The daemons are in /usr/sbin, which a user's PATH may lack.
        path = env.get("PATH", os.defpath).split(os.pathsep)
        env["PATH"] = os.pathsep.join(path + [p for p in _SBIN if p not in path])
        self.env = env
        self._spawn_watchdog()

    def _node_line(self):
        """The hardware part of the node's line, from `slurmd -C`, with RealMemory lowered."""
        line = ""
        try:
            out = subprocess.run([self.programs["slurmd"], "-C"], env=self.env,
                                 timeout=min(10, self.start_timeout),
                                 stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                 universal_newlines=True).stdout
            line = next((l for l in out.splitlines() if l.startswith("NodeName=")), "")
        except (OSError, subprocess.SubprocessError):
            pass
        words = [w for w in line.split()[1:] if "=" in w]
        if not any(w.startswith("CPUs=") for w in words):
            words = ["CPUs=%d" % (os.cpu_count() or 1)]

        def lower_memory(word):
            # A VM's balloon can take memory back; a node reporting less than its RealMemory
            # drains ("Low RealMemory"), so ask for 90 % of what it has now.
            key, _, value = word.partition("=")
            if key == "RealMemory" and value.isdigit():
                return "RealMemory=%d" % max(1, int(value) * 9 // 10)
            return word
        return " ".join(lower_memory(w) for w in words)

    def _write_conf(self):
        user = pwd.getpwuid(os.getuid()).pw_name
        f = self.folder
        lines = [
            "# Written by tests/farm/slurm_cluster.py; docs/farm.md says why each line is here.",
            "ClusterName=%s" % self.name,
            "SlurmctldHost=localhost(127.0.0.1)",
            "SlurmctldPort=%d" % self.ctld_port,
            "SlurmdPort=%d" % self.slurmd_port,
            # Listen on 127.0.0.1 only where the host name resolves there (see
            # loopback_only_possible); else on all addresses, reached through 127.0.0.1.
            "CommunicationParameters=NoCtldInAddrAny,NoInAddrAny" if self.loopback_only else
            "# CommunicationParameters=NoCtldInAddrAny,NoInAddrAny left out: the host name "
            "%s does not resolve to 127.x" % socket.gethostname(),
            "SlurmUser=%s" % user,
            "SlurmdUser=%s" % user,
            "AuthType=auth/munge",
            "CredType=cred/munge",
            "AuthInfo=socket=%s" % self.munge_socket,
            "MailProg=/bin/true",
            "ProctrackType=proctrack/linuxproc",
            "TaskPlugin=task/none",
            "JobAcctGatherType=jobacct_gather/none",
            "AccountingStorageType=accounting_storage/none",
            "JobCompType=jobcomp/none",
            "MpiDefault=none",
            "PlugStackConfig=%s/plugstack.conf" % f,
            "SelectType=select/cons_tres",
            "SelectTypeParameters=CR_Core",
            "SchedulerType=sched/backfill",
            "SchedulerParameters=batch_sched_delay=0,sched_min_interval=0",
            "MinJobAge=4",
            "KillWait=2",
            "ReturnToService=2",
            "StateSaveLocation=%s" % self.state_dir,
            "SlurmdSpoolDir=%s" % self.spool_dir,
            "SlurmctldPidFile=%s/slurmctld.pid" % self.run_dir,
            "SlurmdPidFile=%s/slurmd.pid" % self.run_dir,
            "SlurmctldLogFile=%s/slurmctld.log" % self.log_dir,
            "SlurmdLogFile=%s/slurmd.log" % self.log_dir,
            "SlurmctldDebug=info",
            "SlurmdDebug=info",
            "NodeName=localhost NodeAddr=127.0.0.1 %s State=UNKNOWN" % self._node_line(),
            "PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP",
        ]
        if self.extra_conf:
            lines.append(self.extra_conf.strip())
        with open(os.path.join(f, "plugstack.conf"), "w") as out:
            out.write("# empty: no SPANK plugins from /etc/slurm\n")
        with open(self.conf, "w") as out:
            out.write("\n".join(lines) + "\n")
        os.chmod(self.conf, 0o644)

    def _log_files(self):
        d = os.path.join(self.folder, "log")
        files = [("slurmctld", os.path.join(d, "slurmctld.log")),
                 ("slurmd", os.path.join(d, "slurmd.log")),
                 ("munged", os.path.join(getattr(self, "munge_dir", d), "munged.log"))]
        files += [("%s stderr" % name, os.path.join(d, "%s.stderr" % name)) for name in DAEMONS]
        files.append(("watchdog stderr", os.path.join(d, "watchdog.stderr")))
        return files

    def _spawn(self, name, argv):
        """Start a daemon in the foreground of its own session (setsid): a Ctrl-C or timeout
        aimed at the test's process group does not reach it before stop() runs."""
        stderr = open(os.path.join(self.log_dir, "%s.stderr" % name), "ab")
        try:
            popen = subprocess.Popen(argv, env=self.env, cwd=self.folder, stdin=subprocess.DEVNULL,
                                     stdout=stderr, stderr=stderr, start_new_session=True)
        finally:
            stderr.close()
        self._daemons[name] = _Daemon(name, popen.pid, popen)
        self._tell_watchdog("pid %d %s\n" % (popen.pid, self._daemons[name].start_time))
        return popen

    def _start_munged(self):
        key = os.path.join(self.munge_dir, "munge.key")
        if not os.path.exists(key):
            result = subprocess.run([self.programs["mungekey"], "--create", "--keyfile=" + key],
                                    env=self.env, stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, universal_newlines=True, timeout=30)
            if result.returncode != 0 or not os.path.exists(key):
                raise SlurmClusterError("mungekey failed: %s" % result.stdout.strip())
            os.chmod(key, 0o600)
        self._spawn("munged", [
            self.programs["munged"], "--foreground", "--force",
            "--key-file=" + key, "--socket=" + self.munge_socket,
            "--pid-file=" + os.path.join(self.munge_dir, "munged.pid"),
            "--log-file=" + os.path.join(self.munge_dir, "munged.log"),
            "--seed-file=" + os.path.join(self.munge_dir, "munged.seed")])
        deadline = time.monotonic() + min(self.start_timeout, 20)
        while not os.path.exists(self.munge_socket):
            if not self._daemons["munged"].alive():
                raise SlurmClusterError("munged exited with status %s\n%s"
                                        % (self._daemons["munged"].popen.returncode, self.logs()))
            if time.monotonic() > deadline:
                raise SlurmClusterError("munged made no socket at %s\n%s"
                                        % (self.munge_socket, self.logs()))
            time.sleep(0.02)

    def _wait_ready(self):
        """Until `scontrol ping` says UP and the node is idle in sinfo (or a daemon dies, or the
        start timeout passes: SlurmClusterError with the logs)."""
        started = time.monotonic()
        deadline = started + self.start_timeout
        ping_up = False
        state = ""
        while True:
            for name in ("munged", "slurmctld", "slurmd"):
                daemon = self._daemons[name]
                log = _tail(os.path.join(self.log_dir, name + ".log"), 200)
                if name != "munged" and "Address already in use" in log:
                    raise _PortClash()
                # After a fatal error slurmctld takes ~10 s to exit: do not wait for that.
                fatal = "fatal:" in log and name != "munged"
                if fatal or not daemon.alive():
                    raise SlurmClusterError(
                        "%s %s while starting\n%s"
                        % (name, "failed" if fatal else
                           "exited with status %s" % daemon.popen.returncode, self.logs()))
            try:
                if not ping_up:
                    # Short: a port taken by a program that never answers holds scontrol for
                    # MessageTimeout (10 s), and the logs are to be looked at meanwhile.
                    out = self.run(["scontrol", "ping"], check=False, timeout=3).stdout
                    ping_up = "is UP" in out
                    if ping_up:
                        self.timings["ping"] = time.monotonic() - started
                if ping_up:
                    state = self.run(["sinfo", "-h", "-n", "localhost", "-o", "%t"],
                                     check=False, timeout=10).stdout.strip()
                    if state == "idle":
                        return
                    if state.startswith(("drain", "drng", "fail", "inval")):
                        reason = self.run(["sinfo", "-h", "-R"], check=False).stdout
                        raise SlurmClusterError("the node is %s: %s\n%s"
                                                % (state, reason.strip(), self.logs()))
            except subprocess.TimeoutExpired:
                pass
            if time.monotonic() > deadline:
                raise SlurmClusterError(
                    "the cluster did not come up in %g s (scontrol ping %s, node state %r)\n%s"
                    % (self.start_timeout, "UP" if ping_up else "not UP", state, self.logs()))
            time.sleep(0.05)

    # -- watchdog -----------------------------------------------------------------------------
    def _spawn_watchdog(self):
        """A process outside this one's process tree and session that tears the cluster down if
        this process dies without doing so (SIGKILL, a CTest timeout's tree kill). It reads a
        pipe whose only writer is this process: end of file without "q" means this one died."""
        read_fd, write_fd = os.pipe()
        stderr = open(os.path.join(self.log_dir, "watchdog.stderr"), "ab")
        try:
            argv = [sys.executable, os.path.abspath(__file__), "--watchdog", str(read_fd),
                    self.conf, self.name, self.folder, self.short_folder or "",
                    "1" if self.keep else "0"]
            popen = subprocess.Popen(argv, pass_fds=(read_fd,), stdin=subprocess.DEVNULL,
                                     stdout=subprocess.PIPE, stderr=stderr, env=self._clean_env(),
                                     start_new_session=True, close_fds=True)
        finally:
            os.close(read_fd)
            stderr.close()
        line = popen.stdout.readline()      # the grandchild's pid, once the middle one forked
        popen.stdout.close()
        popen.wait()
        try:
            self._watchdog_pid = int(line)
        except ValueError:
            os.close(write_fd)
            raise SlurmClusterError("the watchdog did not start\n" + self.logs())
        self._watchdog_fd = write_fd

    def _clean_env(self):
        return {k: v for k, v in self.env.items() if k != "SLURM_CONF"}

    def _tell_watchdog(self, text):
        if self._watchdog_fd is not None:
            try:
                os.write(self._watchdog_fd, text.encode())
            except OSError:
                pass

    def _release_watchdog(self):
        if self._watchdog_fd is None:
            return
        self._tell_watchdog("q")
        os.close(self._watchdog_fd)
        self._watchdog_fd = None
        deadline = time.monotonic() + 5
        while self._watchdog_pid and _alive(self._watchdog_pid) and time.monotonic() < deadline:
            time.sleep(0.01)

    # -- stop ---------------------------------------------------------------------------------
    def stop(self):
        """Cancel every job, wait for the queue to empty, stop slurmd, slurmctld and munged, kill
        what is left of this cluster by pid, remove the folder (unless SLURM_CLUSTER_KEEP=1).
        Idempotent; safe after a failed start."""
        if self._stopped or not self._started:
            return
        _stopping[0] += 1
        try:
            t0 = time.monotonic()
            # Each step runs even when one before it failed: leaving nothing matters most.
            # The clients go first: an `sbatch --wait` left behind polls a stopped slurmctld for
            # minutes, and a program under test could submit jobs while they are cancelled.
            for step in (lambda: _end_processes(lambda: _client_processes(self.conf)),
                         self._cancel_jobs, lambda: self._stop_daemons(graceful=True),
                         self._kill_leftovers, self._release_watchdog, self._remove_folder):
                try:
                    step()
                except Exception as error:
                    sys.stderr.write("slurm_cluster: while stopping %s: %r\n"
                                     % (self.folder, error))
            self._stopped = True
            self.timings["stop"] = time.monotonic() - t0
            with _live_lock:
                if self in _live_clusters:
                    _live_clusters.remove(self)
        finally:
            _stopping[0] -= 1
        _raise_pending_signal()

    def _cancel_jobs(self, timeout=20):
        ctld = self._daemons.get("slurmctld")
        if not ctld or not ctld.alive():
            return
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and ctld.alive():
            try:
                out = self.run(["squeue", "-h", "-o", "%A"], check=False, timeout=10)
            except subprocess.TimeoutExpired:
                continue
            if out.returncode != 0:
                break
            jobs = sorted(set(out.stdout.split()))
            if not jobs:
                return
            try:
                # Pending jobs go at once (those waiting on a dependency never satisfied too);
                # running ones get SIGTERM, SIGKILL KillWait seconds later.
                self.run(["scancel"] + jobs, check=False, timeout=10)
            except subprocess.TimeoutExpired:
                pass
            time.sleep(0.2)

    def _stop_daemons(self, graceful):
        # slurmd first (it must not re-register), then slurmctld (it saves its state), munged last.
        for name in ("slurmd", "slurmctld", "munged"):
            daemon = self._daemons.get(name)
            if daemon is None:
                continue
            daemon.signal(signal.SIGTERM if graceful else signal.SIGKILL)
            if not _wait_gone([daemon], 10 if graceful else 3):
                daemon.signal(signal.SIGKILL)
                _wait_gone([daemon], 5)
            if daemon.popen is not None:
                try:
                    daemon.popen.wait(timeout=1)
                except subprocess.TimeoutExpired:
                    pass
        self._daemons = {n: d for n, d in self._daemons.items() if d.alive()}

    def _kill_leftovers(self):
        """Last resort: slurmstepd and job processes still running (a daemon that died, a job
        that ignored SIGTERM with slurmd gone), found in /proc and killed by pid."""
        _end_processes(lambda: _cluster_processes(self.conf, self.name, self._daemons.values()),
                       (signal.SIGKILL,) * 3)
        for daemon in self._daemons.values():
            if daemon.popen is not None:
                try:
                    daemon.popen.wait(timeout=1)
                except subprocess.TimeoutExpired:
                    pass

    def _remove_folder(self):
        if self.keep:
            if self.folder:
                sys.stderr.write("slurm_cluster: kept %s (SLURM_CLUSTER_KEEP)\n" % self.folder)
            return
        for path in (self.folder, self.short_folder):
            if path:
                shutil.rmtree(path, ignore_errors=True)


class _PortClash(Exception):
    pass


def _wait_gone(daemons, timeout):
    deadline = time.monotonic() + timeout
    while any(d.alive() for d in daemons):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


def _end_processes(find, signals=(signal.SIGTERM, signal.SIGKILL, signal.SIGKILL)):
    """Signals the processes find() lists ([(pid, command line)]), one round per signal, each
    round waiting up to 5 s for them to go, until none is left."""
    for signum in signals:
        left = find()
        if not left:
            return
        for pid, _cmd in left:
            try:
                os.kill(pid, signum)
            except OSError:
                pass
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and any(_alive(p) for p, _c in left):
            time.sleep(0.02)


def _ancestors():
    """This process and the ones it descends from (never to be ended as a cluster's client)."""
    pids = set()
    pid = os.getpid()
    while pid > 1 and pid not in pids:
        pids.add(pid)
        stat = _proc_stat(pid)
        pid = stat[1] if stat else 0
    return pids


def _client_processes(conf):
    """[(pid, command line)] of the live processes whose environment holds SLURM_CONF=conf and
    that are not the cluster's (_cluster_processes): its client commands and whatever started
    them with the cluster's environment, this process and its ancestors aside."""
    if not conf:
        return []
    mine = _ancestors()
    theirs = {pid for pid, _cmd in _cluster_processes(conf, None)}
    return sorted((pid, _proc_cmdline(pid)) for pid in _all_pids()
                  if pid not in mine and pid not in theirs and _alive(pid)
                  and _proc_environ(pid).get("SLURM_CONF") == conf)


def _cluster_processes(conf, name, daemons=()):
    """[(pid, command line)] of the live processes of the cluster whose slurm.conf is conf."""
    me = os.getpid()
    found = {}
    known = {d.pid: d for d in daemons}
    for d in daemons:
        if d.alive():
            found[d.pid] = _proc_cmdline(d.pid)
    if not conf:
        return sorted(found.items())
    for pid in _all_pids():
        if pid == me or pid in found or not _alive(pid):
            continue
        env = _proc_environ(pid)
        if not env:
            continue
        ours = env.get("SLURM_CONF") == conf
        comm = _proc_comm(pid)
        # The daemons, slurmctld's slurmscriptd, slurmstepd (slurmd starts it with SLURM_CONF
        # alone in its environment) and the jobs' processes (not the client commands).
        if ours and (comm.startswith(("slurm", "munge")) or "SLURM_JOB_ID" in env):
            found[pid] = _proc_cmdline(pid)
        elif name and env.get("SLURM_CLUSTER_NAME") == name and "SLURM_JOB_ID" in env:
            found[pid] = _proc_cmdline(pid)
        elif ours and pid in known:
            found[pid] = _proc_cmdline(pid)
    return sorted(found.items())


# ---------------------------------------------------------------------------------------------
# The watchdog (python3 slurm_cluster.py --watchdog FD CONF NAME FOLDER SHORT KEEP)

def _watchdog_main(args):
    read_fd = int(args[0])
    conf, name, folder, short_folder, keep = args[1], args[2], args[3], args[4], args[5] == "1"
    # Leave the starter's process tree: fork, print the grandchild's pid, the middle one exits.
    pid = os.fork()
    if pid:
        sys.stdout.write("%d\n" % pid)
        sys.stdout.flush()
        os._exit(0)
    sys.stdout.close()
    for signum in (signal.SIGINT, signal.SIGHUP, signal.SIGTERM, signal.SIGPIPE):
        signal.signal(signum, signal.SIG_IGN)
    daemons = []
    buffer = b""
    while True:
        try:
            data = os.read(read_fd, 4096)
        except InterruptedError:
            continue
        if not data:
            break
        buffer += data
        if b"q" in buffer:
            return 0                         # the starter stopped the cluster itself
        while b"\n" in buffer:
            line, buffer = buffer.split(b"\n", 1)
            words = line.split()
            if len(words) == 3 and words[0] == b"pid" and words[2].isdigit():
                # A daemon, known by pid and start time (never a later process with its pid).
                daemon = _Daemon("daemon", int(words[1]))
                daemon.start_time = int(words[2])
                daemons.append(daemon)
    # The starter died with the cluster up: end the client commands it left (an orphaned
    # `sbatch --wait` would poll the stopped slurmctld for minutes), its jobs and daemons, remove
    # its folder.
    _end_processes(lambda: _client_processes(conf))
    _end_processes(lambda: _cluster_processes(conf, name, daemons))
    if not keep:
        for path in (folder, short_folder):
            if path:
                shutil.rmtree(path, ignore_errors=True)
    sys.stderr.write("slurm_cluster watchdog: the test process died; cluster %s removed\n" % name)
    return 0


# ---------------------------------------------------------------------------------------------
# The self-check

_TASK_SCRIPT = """#!/bin/sh
# One array task: a file per task in {out}; task {fail} fails.
set -e
echo "task $SLURM_ARRAY_TASK_ID of job $SLURM_ARRAY_JOB_ID on $SLURMD_NODENAME" > "{out}/task_$SLURM_ARRAY_TASK_ID"
if [ "$SLURM_ARRAY_TASK_ID" = "{fail}" ]; then exit 3; fi
"""

_COUNT_SCRIPT = """#!/bin/sh
# The merge step: count the array's files.
ls "{out}" | grep -c '^task_' > "{result}"
"""


class _CheckFailed(Exception):
    pass


def _expect(condition, message):
    if not condition:
        raise _CheckFailed(message)


def _submit_wait(cluster, args):
    """Start `sbatch --wait --parsable ...`; return (Popen, job id) once the job is queued
    (sbatch prints and flushes the id before it starts waiting)."""
    popen = subprocess.Popen(["sbatch", "--wait", "--parsable"] + args, env=cluster.env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             universal_newlines=True)
    line = popen.stdout.readline()
    match = re.match(r"(\d+)", line.strip())
    if not match:
        stdout, stderr = popen.communicate()
        raise _CheckFailed("sbatch failed: %s%s%s" % (line, stdout, stderr))
    return popen, match.group(1)


def _job_state(cluster, job_id):
    """(state, reason) of a job from squeue, or None once it has left the queue."""
    out = cluster.run(["squeue", "-h", "-j", job_id, "-o", "%T %r"], check=False).stdout.split()
    if len(out) >= 2:
        return out[0], out[1]
    return None


def _run_array(cluster, root, label, fail_task=None):
    """A 4-task array (sbatch --array=0-3 --wait) and an afterok job counting its files.
    Returns (sbatch's exit status, the dependent job's id, count file, seconds)."""
    out = os.path.join(root, label)
    os.makedirs(out)
    task = os.path.join(root, label + "_task.sh")
    count = os.path.join(root, label + "_count.sh")
    result = os.path.join(root, label + "_count.txt")
    with open(task, "w") as f:
        f.write(_TASK_SCRIPT.format(out=out, fail="none" if fail_task is None else fail_task))
    with open(count, "w") as f:
        f.write(_COUNT_SCRIPT.format(out=out, result=result))
    # The failing task is written into the script, not passed with --export=ALL,VAR=...: any
    # --export but ALL implies --get-user-env, and slurmd then spends ~2.5 s in `su - USER`
    # before each task starts.
    t0 = time.monotonic()
    array, array_id = _submit_wait(cluster, ["--array=0-3",
                                             "-o", os.path.join(root, label + "_%A_%a.out"),
                                             "-D", root, task])
    dependent = cluster.run(["sbatch", "--parsable", "--dependency=afterok:" + array_id,
                             "-o", os.path.join(root, label + "_count.out"), "-D", root,
                             count]).stdout.strip().split(";")[0]
    try:
        array.communicate(timeout=90)
    except subprocess.TimeoutExpired:
        array.kill()
        array.communicate()
        raise _CheckFailed("sbatch --wait of array %s did not return in 90 s" % array_id)
    seconds = time.monotonic() - t0
    files = sorted(n for n in os.listdir(out) if n.startswith("task_"))
    _expect(files == ["task_%d" % i for i in range(4)],
            "%s: the array wrote %s, not task_0..task_3" % (label, files))
    return array.returncode, dependent, result, seconds


def _run_sleep_job(cluster):
    """A `sleep 600` job, once it runs: (its sbatch --wait, still waiting; its id)."""
    waiter, job = _submit_wait(cluster, ["-o", "/dev/null", "--wrap", "sleep 600"])
    _wait_for("job %s to run" % job,
              lambda: (_job_state(cluster, job) or ("",))[0] == "RUNNING", 30)
    return waiter, job


def _child_to_kill():
    """The test process that _check_killed kills outright: a cluster, a running job and its
    sbatch --wait polling; says where they are on one line, then waits to be killed."""
    cluster = SlurmCluster()
    waiter, _job = _run_sleep_job(cluster)
    print(cluster.conf, cluster.name, cluster.folder, waiter.pid, flush=True)
    time.sleep(600)
    return 1


def _check_killed(report=print):
    """A test process killed outright (SIGKILL, as a CTest timeout kills) while its job runs and
    its `sbatch --wait` polls: the watchdog must end the daemons, the job and the orphaned
    client, and remove the folder."""
    child = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--child-to-kill"],
                             stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, universal_newlines=True)
    try:
        words = child.stdout.readline().split()
    finally:
        child.kill()
        _stdout, stderr = child.communicate()
    _expect(len(words) == 4, "the process to kill did not start its cluster: %s" % stderr)
    conf, name, folder, client = words[0], words[1], words[2], int(words[3])
    t0 = time.monotonic()
    keep = os.environ.get("SLURM_CLUSTER_KEEP", "") not in ("", "0")
    _wait_for("the watchdog to end the cluster, its job and its sbatch --wait (pid %d) after "
              "the test process was killed" % client,
              lambda: not (_cluster_processes(conf, name) or _client_processes(conf)
                           or (os.path.exists(folder) and not keep)), 30)
    report("killed outright: the watchdog ended the daemons, the job and the sbatch --wait "
           "client in %.2f s" % (time.monotonic() - t0))


def _wait_for(what, predicate, timeout):
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        _expect(time.monotonic() < deadline, "timed out (%g s) waiting for %s" % (timeout, what))
        time.sleep(0.1)


def _check_one(label="cluster", report=print):
    """Start a cluster, run the arrays, stop it, check nothing is left. Raises on failure."""
    t0 = time.monotonic()
    cluster = SlurmCluster()
    ports = (cluster.ctld_port, cluster.slurmd_port)
    conf, folder = cluster.conf, cluster.folder
    timings = {"start": time.monotonic() - t0}
    try:
        listening = _listeners()
        _expect(all(p in listening for p in ports),
                "slurmctld/slurmd do not listen on %s (listening: %s)" % (ports, sorted(listening)))
        if cluster.loopback_only:
            addresses = set().union(*(listening[p] for p in ports))
            _expect(addresses == {"0100007F"},
                    "the daemons listen on %s, not on 127.0.0.1 alone" % sorted(addresses))
        root = os.path.join(folder, "work")
        os.makedirs(root)
        os.chmod(root, 0o777)

        # 1. A 4-task array and a dependent merge step.
        rc, dependent, result, seconds = _run_array(cluster, root, "ok")
        timings["array"] = seconds
        _expect(rc == 0, "sbatch --wait of the good array exited %d" % rc)
        _wait_for("the afterok job %s" % dependent,
                  lambda: _job_state(cluster, dependent) is None and os.path.exists(result), 30)
        with open(result) as f:
            counted = f.read().strip()
        _expect(counted == "4", "the afterok job counted %r files, not 4" % counted)

        # 2. A failing task: sbatch --wait exits non-zero, the afterok job never runs.
        rc, dependent, result, _ = _run_array(cluster, root, "bad", fail_task=2)
        _expect(rc != 0, "sbatch --wait exited 0 although task 2 failed")
        def held():
            state = _job_state(cluster, dependent)
            if state is None:
                return ("gone", "(cancelled)")
            return state if state[1] == "DependencyNeverSatisfied" else None
        state = _wait_for("job %s to be held by its dependency" % dependent, held, 20)
        _expect(not os.path.exists(result), "the afterok job ran after a failed array")
        timings["never"] = state

        # 3. A job running when the cluster stops (and the pending one above), its
        #    `sbatch --wait` still polling: stop() must cancel both jobs, end the client and
        #    leave no slurmstepd, no sleep.
        waiter, running = _run_sleep_job(cluster)
        # RUNNING comes with the allocation; slurmd starts slurmstepd and the script after.
        def step_seen():
            commands = [cmd for _pid, cmd in cluster.leftover_processes()]
            return (any(c.startswith("slurmstepd") for c in commands) and
                    any(c.startswith("sleep") for c in commands))
        _wait_for("the slurmstepd and the sleep of job %s in /proc (leftover_processes() must "
                  "see job steps)" % running, step_seen, 30)
        daemons = cluster.pids()
        _expect(sorted(daemons) == sorted(DAEMONS), "daemons running: %s" % daemons)
    except BaseException:
        logs = cluster.logs()
        cluster.stop()
        report("%s: failed; the daemons' logs:\n%s" % (label, logs))
        raise
    t1 = time.monotonic()
    cluster.stop()
    timings["stop"] = time.monotonic() - t1
    cluster.stop()                              # idempotent
    left = cluster.leftover_processes()
    _expect(not left, "processes left after stop(): %s" % left)
    _expect(waiter.poll() is not None, "the sbatch --wait of job %s outlived stop()" % running)
    waiter.communicate()
    left = cluster.client_processes()
    _expect(not left, "client processes left after stop(): %s" % left)
    _expect(not cluster.pids(), "daemons left after stop(): %s" % cluster.pids())
    left = _cluster_processes(conf, cluster.name)
    _expect(not left, "processes with this SLURM_CONF left after stop(): %s" % left)
    listening = _listeners()
    _expect(not any(p in listening for p in ports), "a port of %s stays bound" % (ports,))
    _expect(not os.path.exists(folder) or cluster.keep, "the folder %s stays" % folder)
    _expect(not cluster._watchdog_pid or not _alive(cluster._watchdog_pid), "the watchdog stays")
    report("%s: start %.2f s, 4-task array %.2f s, stop %.2f s (with a running and a pending "
           "job), ports %d/%d on %s, held job: %s"
           % (label, timings["start"], timings["array"], timings["stop"], ports[0], ports[1],
              "127.0.0.1" if cluster.loopback_only else "all addresses",
              " ".join(timings["never"])))
    return timings


def _self_check(argv):
    import argparse
    parser = argparse.ArgumentParser(prog="slurm_cluster.py --self-check")
    parser.add_argument("--self-check", action="store_true")
    parser.add_argument("--parallel", type=int, default=1,
                        help="clusters side by side (default 1)")
    parser.add_argument("--repeat", type=int, default=1, help="runs in a row (default 1)")
    parser.add_argument("--deadline", type=float, default=160,
                        help="seconds before the check gives up (under CTest's TIMEOUT 180)")
    args = parser.parse_args(argv)
    try:
        find_programs()
        loopback_only_possible()
    except SlurmUnavailable as error:
        print("SKIP: no Slurm cluster can run here: %s" % error)
        return 77

    # Fail (and clean up) before CTest's timeout kills the process tree.
    def on_alarm(signum, frame):
        raise _CheckFailed("the self-check ran past %g s" % args.deadline)
    signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(int(args.deadline))
    _install_handlers()

    lock = threading.Lock()

    def report(text):
        with lock:
            print(text, flush=True)

    failures = []
    for run in range(args.repeat):
        t0 = time.monotonic()
        if args.parallel == 1:
            try:
                _check_one("run %d" % (run + 1), report)
            except Exception as error:
                failures.append("run %d: %s: %s" % (run + 1, type(error).__name__, error))
        else:
            errors = []

            def worker(i):
                try:
                    _check_one("run %d cluster %d" % (run + 1, i + 1), report)
                except Exception as error:
                    errors.append("run %d cluster %d: %s: %s"
                                  % (run + 1, i + 1, type(error).__name__, error))
            threads = [threading.Thread(target=worker, args=(i,), daemon=True)
                       for i in range(args.parallel)]
            for t in threads:
                t.start()
            try:
                for t in threads:
                    t.join()
            except _CheckFailed as error:       # the deadline: stop what the threads started
                errors.append("run %d: %s" % (run + 1, error))
                _stop_all()
            failures += errors
        report("run %d: %.2f s in all" % (run + 1, time.monotonic() - t0))
    try:
        _check_killed(report)
    except _CheckFailed as error:
        failures.append("killed outright: %s" % error)
    signal.alarm(0)
    if failures:
        print("FAILED:\n" + "\n".join(failures), file=sys.stderr)
        return 1
    print("OK")
    return 0


def main(argv):
    if argv[:1] == ["--watchdog"]:
        return _watchdog_main(argv[1:])
    if "--self-check" in argv:
        return _self_check(argv)
    if argv[:1] == ["--child-to-kill"]:
        return _child_to_kill()
    if argv[:1] == ["--shell"]:
        # A cluster for poking at by hand: a shell with SLURM_CONF set; exit the shell to stop.
        with SlurmCluster() as cluster:
            print("cluster in %s (SLURM_CONF=%s); exit the shell to stop it"
                  % (cluster.folder, cluster.conf))
            subprocess.call([os.environ.get("SHELL", "/bin/sh")], env=cluster.env)
        return 0
    print(__doc__.strip())
    print("\nusage: slurm_cluster.py --self-check [--parallel N] [--repeat N] | --shell")
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
