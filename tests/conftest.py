"""pytest set-up shared by every Python test: where the built programs are (the project itself
is installed in .venv in editable mode: no import paths to set)."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def bindir() -> pathlib.Path:
    """Folder of the host programs (make passes NAVCTL_BIN; default build/host/bin)."""
    return pathlib.Path(os.environ.get("NAVCTL_BIN", ROOT / "build" / "host" / "bin")).resolve()


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT


def need_private_netns():
    """Enters a private network namespace for the SIL (netns.unshare_prefix), or
    environment_missing when there is none."""
    from sil.transport import netns
    try:
        netns.unshare_prefix()
    except netns.NetnsUnavailable as exc:
        environment_missing(f"no private network namespace here: {exc}")


@pytest.fixture(scope="module")
def need_netns():
    """A module's SIL tests need a private network namespace: pytestmark =
    pytest.mark.usefixtures("need_netns")."""
    need_private_netns()


def environment_missing(reason: str):
    """A test's environment is missing (no private namespace, a tool not installed): fails in
    CI (CI=true), where the Makefile installs everything, and skips on a developer's machine."""
    if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        pytest.fail(f"environment missing in CI: {reason}")
    pytest.skip(reason)
