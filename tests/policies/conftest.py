"""Fixtures of the skill tests: one shared ATACOM controller per module."""

from __future__ import annotations

import pytest

from control.atacom import AtacomController, load_atacom_config


@pytest.fixture(scope="module")
def ctrl() -> AtacomController:
    return AtacomController("iiwa14", load_atacom_config(None))
