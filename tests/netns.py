"""Network interfaces of the current network namespace, and bringing loopback up.

Run as a script (``python -I -S tests/netns.py``, as tools/run-tests does inside ``unshare -n``)
it brings ``lo`` up. Interfaces are queried through the kernel (``if_nameindex`` and the
``SIOCGIFFLAGS`` ioctl), which answer for the caller's namespace: ``/sys/class/net`` would show
the namespace that mounted sysfs instead.
"""

import fcntl
import socket
import struct
import sys

_SIOCGIFFLAGS = 0x8913
_SIOCSIFFLAGS = 0x8914
_IFF_UP = 0x1
_IFREQ = "16sh22x"  # struct ifreq: the name, then ifr_flags at the start of a 24-byte union


def interface_flags(name: str) -> int:
    """The ``IFF_*`` flags of interface ``name``."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        request = struct.pack(_IFREQ, name.encode(), 0)
        return struct.unpack(_IFREQ, fcntl.ioctl(sock, _SIOCGIFFLAGS, request))[1]


def interfaces_up() -> list[str]:
    """Names of the interfaces that are administratively up, in index order."""
    return [name for _, name in socket.if_nameindex() if interface_flags(name) & _IFF_UP]


def bring_up(name: str = "lo") -> None:
    """Set ``IFF_UP`` on interface ``name`` (needs CAP_NET_ADMIN in this namespace)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        flags = interface_flags(name)
        fcntl.ioctl(sock, _SIOCSIFFLAGS, struct.pack(_IFREQ, name.encode(), flags | _IFF_UP))


if __name__ == "__main__":
    try:
        bring_up("lo")
    except OSError as error:
        sys.exit(f"netns.py: cannot bring lo up: {error}")
