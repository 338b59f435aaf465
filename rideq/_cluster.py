"""Dask clients for parameter studies and calibration fleets.

``client`` arguments across rideq take ``None`` (run here), a
``dask.distributed.Client``, ``"local"`` (a LocalCluster of single-threaded worker
processes, one per core, started and closed around the call) or a scheduler address
``"tcp://host:8786"``.  dask is imported only when a cluster is asked for.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

from .errors import InputError

__all__ = ["resolve_client", "connect_scheduler", "CONNECT_TIMEOUT_S", "TRIM_KEY"]

#: Dask's nanny starts workers with MALLOC_TRIM_THRESHOLD_=65536.  Setting it at all
#: fixes glibc's mmap threshold at 128 KiB, so every larger array is a fresh mmap
#: that page-faults again: the engine's frequency blocks ran 2-4x slower and a
#: record's calibration 1.5x slower in such a worker on the benchmark machine.
#: Workers rideq starts keep glibc's default (docs/scale.md: your own clusters).
TRIM_KEY = "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_"

CONNECT_TIMEOUT_S = 5.0
"""Seconds to wait for a scheduler before refusing its address."""


def resolve_client(client: Any) -> tuple[Any, Callable[[], None]]:
    """(client, close): ``"local"`` starts a LocalCluster, a string is a scheduler
    address, anything else (None, a Client) is returned as it is with a no-op close."""
    if client is None or not isinstance(client, str):
        return client, lambda: None
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ImportError(
            f"client={client!r} needs dask.distributed: pip install 'rideq[dask]'"
        ) from None
    if client == "local":
        import dask

        with dask.config.set({TRIM_KEY: None}):
            cluster = LocalCluster(processes=True, threads_per_worker=1)
        c = Client(cluster)

        def close() -> None:
            c.close()
            cluster.close()

        return c, close
    c = connect_scheduler(client)
    return c, c.close


def connect_scheduler(address: str):
    """A :class:`dask.distributed.Client` on ``address`` (``tcp://host:port``), or an
    InputError naming the address — a malformed address at once, an unreachable one
    within :data:`CONNECT_TIMEOUT_S`."""
    from dask.distributed import Client

    if not isinstance(address, str) or not re.fullmatch(
        r"(tcp|tls|inproc|ucx|ws|wss)://(\[[0-9A-Fa-f:.]+\]|[^\s/:\[\]]+)(:\d{1,5})?/?",
        address.strip(),
    ):
        raise InputError(
            f"scheduler {address!r}: not a scheduler address (expected e.g. tcp://host:8786)"
        )
    try:
        return Client(address.strip(), timeout=f"{CONNECT_TIMEOUT_S}s")
    except (OSError, TimeoutError, ValueError) as exc:
        cause = " ".join(str(exc).split())[:160] or type(exc).__name__
        raise InputError(
            f"scheduler {address}: cannot connect within {CONNECT_TIMEOUT_S:g} s ({cause})"
        ) from None
