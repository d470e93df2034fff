"""python -m sil COMMAND ... : the SIL runner. Commands: track, plan, navigate, navigate-compare, sweep, reproduce."""
import importlib
import sys

from sil import __version__

COMMANDS = {
    "track": ("sil.track", "run the tracking experiment through the SIL (node + plant processes)"),
    "plan": ("sil.plan", "run a planner scenario through the SIL"),
    "navigate": ("sil.navigate", "plan on the map, then drive the plan with ILC-MFAC over laps"),
    "navigate-compare": ("sil.navigate_compare", "navigation: SISO x2 against MIMO 2x2, with and "
                         "without the Q-filter, over 50 laps"),
    "sweep": ("sil.sweep.cli", "a campaign: a parameter grid / random draw x seeds (SWEEP.json)"),
    "reproduce": ("sil.reproduce", "the whole reproduction of the paper (make sil)"),
}


def usage(out) -> None:
    out.write("usage: python -m sil COMMAND [options]   (COMMAND --help for its options)\n")
    for name, (_, text) in COMMANDS.items():
        out.write(f"  {name:10s} {text}\n")


def main(argv: list) -> int:
    if not argv or argv[0] in ("-h", "--help"):
        usage(sys.stdout if argv else sys.stderr)
        return 0 if argv else 2
    if argv[0] == "--version":
        print(f"sil {__version__}")
        return 0
    cmd = COMMANDS.get(argv[0])
    if cmd is None:
        sys.stderr.write(f"sil: unknown command {argv[0]!r}\n")
        usage(sys.stderr)
        return 2
    try:
        mod = importlib.import_module(cmd[0])
    except ModuleNotFoundError as exc:
        if exc.name != cmd[0]:
            raise
        sys.stderr.write(f"sil: command {argv[0]!r} is not available in this build\n")
        return 2
    return int(mod.main(argv[1:]) or 0)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
