"""One command for a federated run on Flower on this machine (``python -m fireswarm flower``):
TLS certificates and one key pair per node, a SuperLink with TLS and SuperNode
authentication, every node's public key registered, the world process, one SuperNode per
UAV, then ``flwr run``; everything is stopped at the end, or on the first failure.

Everything lives in the work folder (default ``OUT.flower/`` beside the run folder):
``certs/``, ``keys/``, ``flwr-home/`` (the Flower CLI's config), ``nodes/uav_K/`` (each
node's checkpoint) and ``logs/`` (one log per process). Several hosts: docs/flower.md.
"""

from __future__ import annotations

import datetime
import ipaddress
import json
import os
import shlex
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from ..runs import FILES
from .settings import Settings

APP = Path(__file__).parent / "app"
CONNECTION = "fireswarm"


def free_port() -> int:
    """A TCP port free on loopback now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for_port(port: int, timeout_s: float, proc: subprocess.Popen | None = None, what: str = "") -> None:
    """Until something listens on loopback ``port``; refuses a process that died first."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc is not None and proc.poll() is not None:
            raise RuntimeError(f"{what} exited with code {proc.returncode} before listening on {port}")
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    raise RuntimeError(f"{what}: nothing listens on port {port} after {timeout_s} s")


def make_certificates(folder: Path, hosts: list[str]) -> dict[str, Path]:
    """A certificate authority and a server certificate it signs for ``hosts`` (names or
    IP addresses); ``{"ca", "cert", "key"}`` paths."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import NameOID

    folder.mkdir(parents=True, exist_ok=True)
    now = datetime.datetime.now(datetime.timezone.utc)
    ca_key = ec.generate_private_key(ec.SECP384R1())
    ca_name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "fireswarm test CA")])
    ca = (
        x509.CertificateBuilder()
        .subject_name(ca_name)
        .issuer_name(ca_name)
        .public_key(ca_key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=30))
        .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True)
        .sign(ca_key, hashes.SHA256())
    )
    key = ec.generate_private_key(ec.SECP384R1())
    names: list[x509.GeneralName] = []
    for h in hosts:
        try:
            names.append(x509.IPAddress(ipaddress.ip_address(h)))
        except ValueError:
            names.append(x509.DNSName(h))
    cert = (
        x509.CertificateBuilder()
        .subject_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, hosts[0])]))
        .issuer_name(ca_name)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=30))
        .add_extension(x509.SubjectAlternativeName(names), critical=False)
        .sign(ca_key, hashes.SHA256())
    )
    paths = {"ca": folder / "ca.crt", "cert": folder / "server.pem", "key": folder / "server.key"}
    paths["ca"].write_bytes(ca.public_bytes(serialization.Encoding.PEM))
    paths["cert"].write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    paths["key"].write_bytes(
        key.private_bytes(
            serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption()
        )
    )
    return paths


def make_node_key(folder: Path, name: str) -> tuple[Path, Path]:
    """An EC key pair in OpenSSH format for SuperNode authentication; ``(private, public)``."""
    from cryptography.hazmat.primitives import serialization
    from cryptography.hazmat.primitives.asymmetric import ec

    folder.mkdir(parents=True, exist_ok=True)
    key = ec.generate_private_key(ec.SECP384R1())
    private, public = folder / name, folder / f"{name}.pub"
    private.write_bytes(
        key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.OpenSSH, serialization.NoEncryption())
    )
    private.chmod(0o600)
    public.write_bytes(
        key.public_key().public_bytes(serialization.Encoding.OpenSSH, serialization.PublicFormat.OpenSSH)
    )
    return private, public


@dataclass
class Federation:
    """The processes of one run on this machine and where they keep their files."""

    work: Path
    secure: bool = True
    procs: dict[str, subprocess.Popen] = field(default_factory=dict)
    superlink_port: int = 0
    certs: dict[str, Path] = field(default_factory=dict)
    #: Each node's private key, and the world's address, once started.
    keys: list[Path] = field(default_factory=list)
    world: str = ""
    #: Nodes being restarted, and until when.
    restarting: dict[int, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.work = self.work.resolve()
        for sub in ("logs", "keys", "nodes", "flwr-home"):
            (self.work / sub).mkdir(parents=True, exist_ok=True)
        bindir = str(Path(sys.executable).parent)
        # The Flower executables next to this Python; runtime installs stay off.
        self.env = {
            **os.environ,
            "FLWR_HOME": str(self.work / "flwr-home"),
            "PATH": bindir + os.pathsep + os.environ.get("PATH", ""),
            "FLWR_DISABLE_RUNTIME_DEPENDENCY_INSTALLATION": "1",
            "PYTHONUNBUFFERED": "1",
        }

    def spawn(self, name: str, argv: list[str]) -> subprocess.Popen:
        log = open(self.work / "logs" / f"{name}.log", "ab")
        log.write(f"$ {shlex.join(argv)}\n".encode())
        log.flush()
        p = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=self.env, start_new_session=True)
        self.procs[name] = p
        return p

    def log(self, name: str) -> str:
        path = self.work / "logs" / f"{name}.log"
        return path.read_text(errors="replace") if path.exists() else ""

    def start_superlink(self, timeout_s: float = 60.0) -> None:
        self.superlink_port = free_port()
        argv = ["flower-superlink", "--port", str(self.superlink_port), "--disable-runtime-dependency-installation"]
        if self.secure:
            self.certs = make_certificates(self.work / "certs", ["127.0.0.1", "localhost"])
            argv += [
                "--ssl-ca-certfile", str(self.certs["ca"]),
                "--ssl-certfile", str(self.certs["cert"]),
                "--ssl-keyfile", str(self.certs["key"]),
                "--enable-supernode-auth",
            ]  # fmt: skip
        else:
            argv.append("--insecure")
        p = self.spawn("superlink", argv)
        wait_for_port(self.superlink_port, timeout_s, p, "flower-superlink")
        conn = {"address": f"127.0.0.1:{self.superlink_port}"}
        conn.update({"root-certificates": str(self.certs["ca"])} if self.secure else {"insecure": True})
        lines = [f'[superlink]\ndefault = "{CONNECTION}"\n', f"[superlink.{CONNECTION}]"]
        lines += [f"{k} = {json.dumps(v)}" for k, v in conn.items()]
        (self.work / "flwr-home" / "config.toml").write_text("\n".join(lines) + "\n")

    def node_key(self, agent: int | str) -> tuple[Path, Path]:
        return make_node_key(self.work / "keys", f"uav_{agent}")

    def register(self, public: Path) -> None:
        """Registers a node's public key with the SuperLink (``flwr supernode register``)."""
        r = subprocess.run(
            ["flwr", "supernode", "register", str(public), CONNECTION],
            env=self.env, capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        if r.returncode != 0:
            raise RuntimeError(f"flwr supernode register {public.name}: {r.stdout}{r.stderr}")

    def start_world(self, s: Settings, episodes: int, port: int, step_timeout_s: float, join_timeout_s: float) -> None:
        argv = [
            sys.executable, "-m", "fireswarm", "world", s.scenario, "--method", s.method, "--seed", str(s.seed),
            "--listen", f"127.0.0.1:{port}", "--step-timeout-s", str(step_timeout_s),
            "--join-timeout-s", str(join_timeout_s), "--log", str(self.work / "world.jsonl"),
        ]  # fmt: skip
        if episodes:
            argv += ["--episodes", str(episodes)]
        for o in s.overrides:
            argv += ["--set", o]
        p = self.spawn("world", argv)
        wait_for_port(port, 600, p, "the world")

    def start_node(self, agent: int, private_key: Path | None, world: str) -> subprocess.Popen:
        state = self.work / "nodes" / f"uav_{agent}"
        state.mkdir(parents=True, exist_ok=True)
        config = f"agent={agent} state-dir={json.dumps(str(state))} world={json.dumps(world)}"
        argv = [
            "flower-supernode", "--superlink", f"127.0.0.1:{self.superlink_port}",
            "--port", str(free_port()), "--node-config", config,
        ]  # fmt: skip
        if self.secure:
            argv += ["--root-certificates", str(self.certs["ca"])]
            if private_key is not None:
                argv += ["--auth-supernode-private-key", str(private_key)]
        else:
            argv.append("--insecure")
        return self.spawn(f"uav_{agent}", argv)

    def kill(self, name: str) -> None:
        """Kills process ``name`` and its children at once (SIGKILL), as a crash would. It is
        no longer one of :func:`launch`'s processes: it stays down until :meth:`restart_node`."""
        p = self.procs.pop(name)
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
        p.wait()

    def restart_node(self, agent: int, within_s: float = 300.0) -> subprocess.Popen:
        """Starts UAV ``agent``'s SuperNode again, with its key and its checkpoint folder.
        The SuperLink lets the key in again only once it has seen the old node go silent
        (two missed heartbeats), so :func:`launch` starts it again whenever it exits, for
        ``within_s`` seconds."""
        self.restarting[agent] = time.monotonic() + within_s
        return self.start_node(agent, self.keys[agent] if self.secure else None, self.world)

    def flwr_run(self, s: Settings) -> subprocess.Popen:
        # Each value as TOML: strings quoted, numbers as they are.
        pairs = " ".join(f"{k}={json.dumps(v)}" for k, v in s.run_config().items())
        return self.spawn("flwr-run", ["flwr", "run", str(APP), CONNECTION, "--run-config", pairs, "--stream"])

    def stop(self) -> None:
        """Stops every process this federation started (their whole process groups)."""
        for p in self.procs.values():
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass
        deadline = time.monotonic() + 10
        for p in self.procs.values():
            try:
                p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def launch(
    s: Settings,
    n_agents: int,
    episodes: int,
    work: Path,
    secure: bool = True,
    step_timeout_s: float = 30.0,
    join_timeout_s: float = 120.0,
    timeout_s: float = 3600.0,
    watch: Callable[[Federation], None] | None = None,
) -> Path:
    """The whole run on this machine; returns the run folder ``s.out``. ``watch`` (if any)
    is called with the federation about twice a second while the run goes on (the tests
    kill and restart nodes from it)."""
    fed = Federation(work, secure=secure)
    try:
        fed.start_superlink()
        keys = []
        for agent in range(n_agents):
            private, public = fed.node_key(agent)
            if secure:
                fed.register(public)
            keys.append(private)
        world_port = free_port()
        world = f"127.0.0.1:{world_port}"
        s = Settings(**{**s.__dict__, "world": world})
        fed.start_world(s, episodes, world_port, step_timeout_s, join_timeout_s)
        fed.keys, fed.world = keys, world
        for agent in range(n_agents):
            fed.start_node(agent, keys[agent] if secure else None, world)
        run = fed.flwr_run(s)
        deadline = time.monotonic() + timeout_s
        while run.poll() is None:
            for name, p in list(fed.procs.items()):
                # The world ends once its episodes are flown; anything else must not end.
                if name == "flwr-run" or p.poll() is None or (name == "world" and p.returncode == 0):
                    continue
                agent = int(name.removeprefix("uav_")) if name.startswith("uav_") else -1
                if time.monotonic() < fed.restarting.get(agent, 0.0):
                    time.sleep(2.0)
                    fed.restart_node(agent, fed.restarting[agent] - time.monotonic())
                    continue
                raise RuntimeError(f"{name} exited with code {p.returncode}:\n{fed.log(name)[-3000:]}")
            if time.monotonic() > deadline:
                raise RuntimeError(f"the run did not finish within {timeout_s} s")
            if watch is not None:
                watch(fed)
            time.sleep(0.5)
        out = Path(s.out)
        summary = out / FILES["summary"]
        if run.returncode != 0 or not summary.exists():
            raise RuntimeError(f"flwr run (exit code {run.returncode}) wrote no {summary}:\n{fed.log('flwr-run')[-4000:]}")
        return out
    finally:
        fed.stop()
