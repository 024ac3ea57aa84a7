"""The planner's strategies as interfaces: what a controller and a route worker must offer.

The planner (``planner.py``) calls them only through these methods; the implementations are
``law_controller.LawController`` (law (26)) and ``galicki.GalickiController`` (32), and
``route_worker.InlineRouteWorker`` and ``route_worker.ProcessRouteWorker``.
``typing.runtime_checkable`` lets a test or a factory check an object against them.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class Controller(Protocol):
    """One control period of the planned motion: ``advance`` integrates the planned state
    (q, q_dot) over ``h`` towards ``target`` = (P, P_dot, P_ddot) with the push of (21)
    (``push``, ``damping``) and returns an ``Advance`` (``q_next``, ``q_dot_next``,
    ``q_ddot``, ``acceleration_scale``); ``reset`` forgets what it kept between periods."""

    def advance(
        self,
        q,
        q_dot,
        target,
        gains,
        push,
        damping,
        control_map,
        model,
        h,
        avoidance=None,
        platform_target=None,
    ) -> Any: ...

    def reset(self) -> None: ...


@runtime_checkable
class RouteWorker(Protocol):
    """Where route searches run: ``submit`` a ``RouteRequest`` (replacing one in flight),
    ``poll`` its ``Route`` once decided (else None), ``cancel`` it, ``close`` the worker."""

    def submit(self, request) -> None: ...

    def poll(self) -> Any: ...

    def cancel(self) -> None: ...

    def close(self) -> None: ...
