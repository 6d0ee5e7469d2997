"""Control URLs: which controller a run talks to, and how.

``tcp://HOST:PORT``
    urblc connects to a controller that serves urblc protocol frames (the paper's
    direction: the simulation is the client); see ``urblc.link.client``.
``modelica://HOST:PORT``
    urblc speaks the original library's ``modelica_bridge`` format to its ROS node (also
    a server); see ``urblc.link.modelica``.

IPv6 addresses go in brackets (``tcp://[::1]:9000``). ``urblc serve`` (the simulator as
the server) takes a port instead, see ``urblc.link.server``.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from urblc.errors import UrblcError
from urblc.link.sources import HOLD, LiveSource, ToCommand

SCHEMES = {
    "tcp": "urblc protocol, urblc connects to the controller",
    "modelica": "the original modelica_bridge format, urblc connects to its node",
}

_FORM = "tcp://HOST:PORT or modelica://HOST:PORT"
_SCHEME = re.compile(r"^(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://(?P<rest>.*)$")
_HOST = re.compile(r"^[A-Za-z0-9_]([A-Za-z0-9_.-]*[A-Za-z0-9_])?$")
_IPV6 = re.compile(r"^[0-9A-Fa-f:.]+(%[A-Za-z0-9_.-]+)?$")


def _valid_schemes() -> str:
    return ", ".join(f"{name} ({meaning})" for name, meaning in SCHEMES.items())


def parse_control_url(text: str) -> tuple[str, str, int]:
    """``"tcp://127.0.0.1:9000"`` -> ``("tcp", "127.0.0.1", 9000)``; ``UrblcError`` if invalid."""
    if not isinstance(text, str) or not text.strip():
        raise UrblcError(f"the control URL is empty; expected {_FORM}")
    text = text.strip()
    match = _SCHEME.match(text)
    if match is None:
        hint = f" (did you mean tcp://{text}?)" if re.match(r"^[^:/]+:\d+$", text) else ""
        raise UrblcError(f"control URL {text!r} has no scheme{hint}; expected {_FORM}")
    scheme = match["scheme"].lower()
    if scheme not in SCHEMES:
        raise UrblcError(
            f"control URL {text!r}: unknown scheme '{scheme}'; valid schemes are: "
            f"{_valid_schemes()}"
        )
    rest = match["rest"]
    if rest.endswith("/"):
        rest = rest[:-1]
    form = f"expected {scheme}://HOST:PORT"
    if any(c in rest for c in "/?#@"):
        raise UrblcError(f"control URL {text!r}: unexpected path, query or user name; {form}")
    if rest.startswith("["):
        end = rest.find("]")
        if end < 0:
            raise UrblcError(f"control URL {text!r}: unclosed '[' in the host; {form}")
        host, after = rest[1:end], rest[end + 1 :]
        if not _IPV6.match(host):
            raise UrblcError(f"control URL {text!r}: invalid IPv6 address {host!r}")
        if not after:
            raise UrblcError(f"control URL {text!r}: missing port; {form}")
        if not after.startswith(":"):
            raise UrblcError(f"control URL {text!r}: expected ':PORT' after ']'; {form}")
        port_text = after[1:]
    else:
        if rest.count(":") > 1:
            raise UrblcError(
                f"control URL {text!r}: IPv6 addresses go in brackets, e.g. {scheme}://[::1]:9000"
            )
        host, sep, port_text = rest.partition(":")
        if not sep:
            raise UrblcError(f"control URL {text!r}: missing port; {form}")
        if not host:
            raise UrblcError(f"control URL {text!r}: missing host; {form}")
        if not _HOST.match(host):
            raise UrblcError(f"control URL {text!r}: invalid host name {host!r}")
    if not port_text:
        raise UrblcError(f"control URL {text!r}: missing port; {form}")
    if not (port_text.isascii() and port_text.isdigit()):
        raise UrblcError(f"control URL {text!r}: port {port_text!r} is not a number")
    port = int(port_text)
    if not 1 <= port <= 65535:
        raise UrblcError(f"control URL {text!r}: port {port} is out of range (1 to 65535)")
    return scheme, host, port


def open_control_url(
    url: str,
    thrusters: Sequence[str],
    control_period: float,
    vehicle_name: str,
    to_command: ToCommand,
    hold: float = HOLD,
) -> LiveSource:
    """The live command source a control URL names, started (it connects in the background).

    ``to_command`` maps urblc protocol commands to per-thruster u (unused by
    ``modelica://``, whose replies already are per-thruster commands).
    """
    scheme, host, port = parse_control_url(url)
    if scheme == "tcp":
        from urblc.link.client import TcpClientSource

        return TcpClientSource(
            host, port, thrusters, control_period, vehicle_name, to_command, hold=hold
        )
    from urblc.link.modelica import ModelicaBridgeSource

    return ModelicaBridgeSource(host, port, thrusters, hold=hold)
