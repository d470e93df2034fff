"""navctl software-in-the-loop harness: plant processes, scenarios, the runner."""
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent
__version__ = (ROOT / "VERSION").read_text().strip()
