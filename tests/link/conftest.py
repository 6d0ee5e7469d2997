"""Fixtures for the live-link tests: a fake controller and sources that are always closed."""

from __future__ import annotations

import logging

import pytest
from linkfakes import NAMES, Controller, to_command

from urblc.link.client import TcpClientSource
from urblc.link.server import TcpServerSource


@pytest.fixture
def link_log(caplog):
    """The ``urblc.link`` records (INFO and up) of a test."""
    caplog.set_level(logging.INFO, logger="urblc.link")
    return caplog


@pytest.fixture
def controller():
    ctl = Controller()
    yield ctl
    ctl.close()


@pytest.fixture
def client():
    """``client(port, **options)``: a TcpClientSource for the 6-thruster test vehicle."""
    made: list[TcpClientSource] = []

    def make(port: int, **options) -> TcpClientSource:
        source = TcpClientSource(
            port=port,
            host="127.0.0.1",
            thrusters=NAMES,
            control_period=0.02,
            vehicle_name="testrov",
            to_command=to_command,
            **options,
        )
        made.append(source)
        return source

    yield make
    for source in made:
        source.close()


@pytest.fixture
def server():
    """``server(**options)``: a TcpServerSource on a free loopback port."""
    made: list[TcpServerSource] = []

    def make(**options) -> TcpServerSource:
        source = TcpServerSource(
            0,
            thrusters=NAMES,
            control_period=0.02,
            vehicle_name="testrov",
            to_command=to_command,
            **options,
        )
        made.append(source)
        return source

    yield make
    for source in made:
        source.close()
