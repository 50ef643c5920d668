"""Where a run's robots live: their namespaces, which of them this command starts, and the DDS
set-up that lets robots on other computers join.

On one host every process keeps DDS on loopback (launcher.ros_env). With `--dds-address`,
DDS uses that interface only (UDPv4 bound to the address, no shared memory: the processes
talk over the network even when some share a machine), finds its peers through
ROS_STATIC_PEERS (multicast is not needed) with a discovery range that reaches the subnet,
and every process of the run uses the same ROS_DOMAIN_ID (`--domain`), which the other hosts
are given.
"""

from __future__ import annotations

import ipaddress
import re
import socket
from dataclasses import dataclass
from pathlib import Path

from trigrid_agent import topics

from .errors import UsageError
from .launcher import dds_env

PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<!-- trigrid across hosts: UDPv4 on {address} only, no shared memory, unicast discovery. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>trigrid_udp_host</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>{address}</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>120</maxInitialPeersRange>
        <!-- as on one host: a full receive buffer drops datagrams until the next heartbeat -->
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="trigrid_host" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>trigrid_udp_host</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
    <!-- a missed sample is resent at the writer's next heartbeat: 3 s by default -->
    <data_writer profile_name="trigrid_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
"""


SERVICES_UP_TO = 24  # robot processes whose nodes keep their parameter services by default
# DDS participants one host can hold in one domain: discovery sends its announcements to the
# ports of participant ids 0..MAX_PARTICIPANTS - 1 (maxInitialPeersRange in both profiles),
# and a domain has ports for no more. A participant beyond is never announced to.
MAX_PARTICIPANTS = 120


def check_participants(processes: int, what: str) -> None:
    """Refuse a host's share of a run that has more DDS participants than discovery reaches."""
    if processes > MAX_PARTICIPANTS:
        raise UsageError(f"{what} would be {processes} DDS participants on this host, and "
                         f"discovery reaches {MAX_PARTICIPANTS} a domain: host several robots "
                         "in each process (--robots-per-process K)")


@dataclass(frozen=True)
class Hosting:
    namespaces: tuple[str, ...] = ()     # per robot in id order; () is /robot_<i>
    elsewhere: frozenset[int] = frozenset()  # robots this command does not start
    domain: int | None = None            # None: a private one on this machine
    address: str | None = None           # this host's DDS address; None: loopback only
    peers: tuple[str, ...] = ()          # the other hosts' addresses
    ready_timeout: float = 120.0
    remaps: tuple[str, ...] = ()         # the world's topic remaps, FROM:=TO (ROS syntax)
    discovery_server: bool = False       # a Fast DDS discovery server instead of simple DDS
    robots_per_process: int = 1          # robots sharing one agent process (and participant)
    parameter_services: bool | None = None  # robots' parameter services; None: up to
                                            # SERVICES_UP_TO processes

    def robot_services(self, processes: int) -> bool:
        """Whether the robots this command starts offer parameter services. Above
        SERVICES_UP_TO processes they do not unless asked: a robot node is then 4 DDS
        endpoints instead of 19, and discovery (every participant learns every other's
        endpoints) is what slows start-up at 50 processes and loses robots at 100."""
        if self.parameter_services is not None:
            return self.parameter_services
        return processes <= SERVICES_UP_TO

    @property
    def across_hosts(self) -> bool:
        return self.address is not None

    def namespace(self, robot_id: int) -> str:
        return self.namespaces[robot_id - 1] if self.namespaces else topics.namespace(robot_id)


_TOPIC = re.compile(r"(/[A-Za-z_][A-Za-z0-9_]*)+")


def parse_remaps(rules: list[str] | None) -> tuple[str, ...]:
    """World-side remap rules, FROM:=TO with both absolute topic names: what a robot started
    by hand with `-r observation:=/relay/obs_3` needs the world to do with /robot_3/observation
    so that both ends of the topic agree, as every ROS remap of a connection does."""
    out = []
    for rule in rules or ():
        src, sep, dst = rule.partition(":=")
        if not sep or not _TOPIC.fullmatch(src) or not _TOPIC.fullmatch(dst):
            raise UsageError(f"--remap {rule!r}: write FROM:=TO with absolute topic names, "
                             "e.g. /robot_3/observation:=/relay/obs_3")
        out.append(rule)
    return tuple(out)


def parse_ids(text: str, robots: int, what: str) -> frozenset[int]:
    """'3', '2-4', '1,3-5' or 'all' as robot ids within 1..robots."""
    if text.strip() == "all":
        return frozenset(range(1, robots + 1))
    out: set[int] = set()
    try:
        for part in text.split(","):
            lo, _, hi = part.strip().partition("-")
            a, b = int(lo), int(hi or lo)
            if a > b:
                raise ValueError
            out.update(range(a, b + 1))
    except ValueError:
        raise UsageError(f"{what} must be robot ids like 3, 2-4 or 1,3-5 (or all), got "
                         f"{text!r}") from None
    bad = sorted(i for i in out if not 1 <= i <= robots)
    if bad:
        raise UsageError(f"{what} names robots {bad}, but the run's ids are 1..{robots}")
    return frozenset(out)


def parse_namespaces(text: str | None, robots: int) -> tuple[str, ...]:
    if not text:
        return ()
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    try:
        return topics.check_namespaces(names, robots, "--namespaces")
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def parse_dds(address: str | None, peers: str | None, domain: int | None
              ) -> tuple[str | None, tuple[str, ...]]:
    """(address, peers), checked: IPv4 addresses, and a domain id to share with the peers."""
    if address is None:
        if peers:
            raise UsageError("--dds-peers needs --dds-address (this host's address on the "
                             "network the peers are on)")
        return None, ()
    if domain is None:
        raise UsageError("--dds-address needs --domain N (0-101): every host of the run must "
                         "use the same ROS_DOMAIN_ID")
    got = [address] + [p.strip() for p in (peers or "").split(",") if p.strip()]
    for a in got:
        try:
            ipaddress.IPv4Address(a)
        except ValueError:
            raise UsageError(f"{a!r} is not an IPv4 address (--dds-address, --dds-peers)"
                             ) from None
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:   # DDS would bind nothing and wait forever: say so now
            probe.bind((address, 0))
        except OSError:
            raise UsageError(f"--dds-address {address} is not an address of this host: give "
                             "the address of its interface on the robots' network") from None
    return address, tuple(got[1:])


def check_domain(domain: int | None) -> int | None:
    if domain is not None and not 0 <= domain <= 101:
        raise UsageError(f"--domain must be a ROS domain id 0-101, got {domain}")
    return domain


def host_env(domain: int, address: str, peers: tuple[str, ...], profile_dir: Path
             ) -> dict[str, str]:
    """The environment of a process that talks DDS on `address` with `peers` (and the other
    processes on this host, which use the same address)."""
    profile_dir.mkdir(parents=True, exist_ok=True)
    profile = profile_dir / f"fastdds_{address}.xml"
    profile.write_text(PROFILE.format(address=address))
    return dds_env(domain, profile, "SUBNET",
                   ROS_STATIC_PEERS=";".join(dict.fromkeys((address, *peers))))
