"""Fixtures shared by every test package."""

from __future__ import annotations

import socket
from pathlib import Path

import pytest

from shared.paths import srtm_dir


@pytest.fixture(scope="session")
def srtm_tile_dir() -> Path:
    """The folder with the real SRTM tile N49E019.hgt; skips with a clear reason when absent."""
    d = srtm_dir()
    if not (d / "N49E019.hgt").is_file():
        pytest.skip(f"real SRTM tile not found at {d}/N49E019.hgt "
                    "(set STRATOS_DATA_DIR or STRATOS_SRTM_DIR)")
    return d


def free_port(kind: int = socket.SOCK_DGRAM) -> int:
    """A free port on 127.0.0.1 for UDP (default) or TCP (socket.SOCK_STREAM)."""
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def udp_port() -> int:
    return free_port(socket.SOCK_DGRAM)


@pytest.fixture
def tcp_port() -> int:
    return free_port(socket.SOCK_STREAM)
