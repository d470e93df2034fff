"""Fuzz target (atheris) for the Python experiment and scenario loaders: the first byte picks
the loader, the rest is the document (bytes). Invariant: a loader returns a value or raises its
own error type (the message a user sees, exit 2); any other exception (a traceback for the
user: RecursionError, MemoryError, TypeError, OverflowError, KeyError, ...) is a finding.

    .venv/bin/python tests/fuzz/fuzz_py_loaders.py [libFuzzer options] CORPUS_DIR...
    make fuzz-py [FUZZ_SECONDS=60]     (make fuzz-long: FUZZ_RUNS executions)

one_input() runs without atheris too: make test replays the seed corpora through it
(tests/sil/test_hostile_py.py)."""
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

METHODS = ("traditional", "gnron", "conv_vt", "exp_vt")


def one_input(data: bytes) -> None:
    from sil import navigate, safeio, scenario, track
    if not data:
        return
    sel, body = data[0], data[1:]
    which = sel % 3
    if which == 0:  # a scenario file (sil.scenario: the twin of the C loader)
        try:
            scenario.parse(body, METHODS[(sel // 3) % 4])
        except scenario.ScenarioError:
            pass
        return
    try:
        doc = safeio.loads_strict(body)
    except safeio.InputError:
        return
    if which == 1:  # a tracking experiment (sil track EXP.json)
        try:
            track.effective(track.check_experiment(doc), {})
        except track.ExperimentError:
            pass
    else:  # a navigation experiment (sil navigate EXP.json): main's accepted errors
        if not isinstance(doc, dict):
            return
        try:
            navigate.effective(doc)
        except (navigate.NavError, TypeError, ValueError, OverflowError):
            pass


def main() -> None:
    import atheris
    with atheris.instrument_imports():
        import sil.navigate  # noqa: F401
        import sil.safeio  # noqa: F401
        import sil.scenario  # noqa: F401
        import sil.track  # noqa: F401
    atheris.Setup(sys.argv, one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
