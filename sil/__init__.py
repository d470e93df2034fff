"""navctl software-in-the-loop harness: plant processes, scenarios, the runner."""
import importlib.metadata
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _version() -> str:
    """The checkout's VERSION, or the installed distribution's (a `pip install .` copy of sil has
    no checkout around it; it still needs a checkout's build/ to run the SIL)."""
    try:
        return (ROOT / "VERSION").read_text().strip()
    except OSError:
        try:
            return importlib.metadata.version("navctl")
        except importlib.metadata.PackageNotFoundError:
            return "unknown"


__version__ = _version()
