"""Network connection strings checked before a socket is made: a typo is bad input, not a link failure.

`udpout:127.0.0.1:0`, `udpout::14550`, `udpin:127.0.0.1:99999` or `garbage` are mistakes in
what the user typed (exit 2), and are refused here with one line naming the string; pymavlink
and `socket` would otherwise turn them into an OverflowError traceback or a silent "no
HEARTBEAT" after the whole timeout (exit 3). An unresolvable host is a link failure (exit 3)
that names the host.

Ports are 1-65535; a listening endpoint (`udpin:`, `tcpin:`) may also use 0, which asks the
operating system for a free port (the mocked vehicle then reports the port it got).
"""

from __future__ import annotations

import socket
from dataclasses import dataclass

from ..errors import BadConnectionString, ConnectionFailed, InputError

LISTENING = ("udpin", "tcpin")
SENDING = ("udpout", "udp", "tcp")


@dataclass(frozen=True)
class Endpoint:
    scheme: str  # udpin, udpout, udp, tcp, tcpin
    host: str
    port: int


def parse_endpoint(url: str, schemes: tuple[str, ...] = LISTENING + SENDING, field: str = "connection") -> Endpoint:
    """SCHEME:HOST:PORT with a known scheme, a non-empty host and a port in range; the error
    names `field` (the parameter: `connection` for the ground side, `listen` for the mock)."""

    def bad(reason: str) -> InputError:
        return BadConnectionString(reason) if field == "connection" else InputError(None, field, reason)

    scheme, _, rest = url.partition(":")
    host, _, port_text = rest.rpartition(":")
    usage = f"use {', '.join(s + ':HOST:PORT' for s in schemes)}"
    if scheme not in schemes or not rest:
        raise bad(f"unsupported connection string {url!r} ({usage})")
    if not host:
        raise bad(f"{url}: no host ({usage})")
    if not port_text.isdigit() or len(port_text) > 5:
        raise bad(f"{url}: port {port_text!r} is not a number in 1-65535")
    port = int(port_text)
    lowest = 0 if scheme in LISTENING else 1
    if not lowest <= port <= 65535:
        extra = " (0 only when listening: a free port)" if port == 0 else ""
        raise bad(f"{url}: port {port} is outside 1-65535{extra}")
    return Endpoint(scheme, host, port)


def resolve(endpoint: Endpoint, url: str) -> None:
    """ConnectionFailed naming the host if it does not resolve (a DNS failure may be transient)."""
    try:
        socket.getaddrinfo(endpoint.host, endpoint.port)
    except (socket.gaierror, UnicodeError) as exc:
        raise ConnectionFailed(f"cannot resolve host {endpoint.host!r} of {url}: {getattr(exc, 'strerror', None) or exc}") from None
