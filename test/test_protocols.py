"""core/planning/protocols.py: the shipped controllers and route workers offer the interfaces."""

import pytest

from mobmanip_planner.core.planning.galicki import GalickiController
from mobmanip_planner.core.planning.law_controller import LawController
from mobmanip_planner.core.planning.protocols import Controller, RouteWorker
from mobmanip_planner.core.planning.route_worker import InlineRouteWorker, ProcessRouteWorker


@pytest.mark.parametrize("cls", [LawController, GalickiController])
def test_the_controllers_offer_the_controller_interface(cls):
    assert issubclass(cls, Controller)


@pytest.mark.parametrize("cls", [InlineRouteWorker, ProcessRouteWorker])
def test_the_route_workers_offer_the_route_worker_interface(cls):
    assert issubclass(cls, RouteWorker)


def test_an_object_without_the_methods_is_not_a_route_worker():
    class Half:
        def submit(self, request): ...

    assert not isinstance(Half(), RouteWorker)
