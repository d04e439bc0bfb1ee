"""Test-session set-up shared by every test folder."""

from __future__ import annotations

from recoil_uq.model.kernel import warm_up


def pytest_configure(config):
    # The compiled kernel is compiled (or loaded from its cache) once, in the controller,
    # before the xdist workers start: they then load it from the cache instead of compiling
    # it each at the same time.
    if not hasattr(config, "workerinput"):
        warm_up()
