"""Shared test setup: import arena first so that MuJoCo loads with the offscreen GL backend; the opt-in ``golden``
marker (exact traces, skipped unless ``--golden`` or ``-m golden`` asks for them)."""

from __future__ import annotations

import pytest

import arena  # noqa: F401


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--golden", action="store_true", default=False,
                     help="also run the exact golden-trace checks (tests marked 'golden')")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    # -m golden (or any marker expression naming it) selects them explicitly: run them then, too
    if config.getoption("--golden") or "golden" in (config.getoption("-m") or ""):
        return
    skip = pytest.mark.skip(reason="exact golden trace: opt in with --golden or -m golden")
    for item in items:
        if "golden" in item.keywords:
            item.add_marker(skip)
