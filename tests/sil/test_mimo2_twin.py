"""The Python twin of the mimo2 plant (sil/plants/mimo2.py) gives the C twin's bits: every
y[k+1] and yd[k+1] of a navctl-track --form mimo --m 2 trace (the C plant and reference) is
recomputed in Python from the trace's u[k], both variants."""
import csv
import subprocess

import pytest

from sil.plants import mimo2


@pytest.mark.parametrize("plant", ["mimo2", "mimo2-book"])
def test_python_twin_bit_for_bit(bindir, tmp_path, plant):
    tr = tmp_path / "t.csv"
    subprocess.run([str(bindir / "navctl-track"), "--form", "mimo", "--m", "2", "--plant", plant,
                    "--iterations", "2", "--K", "200", "--quiet", "--trace", str(tr)], check=True,
                   capture_output=True, timeout=60)
    with open(tr, newline="") as f:
        rows = list(csv.DictReader(f))
    p = mimo2.Mimo2Plant("book" if plant == "mimo2-book" else "adapted")
    checked = 0
    by_iter = {}
    for r in rows:
        by_iter.setdefault(int(r["iteration"]), []).append(r)
    for n, steps in by_iter.items():
        p.reset()
        assert float(steps[0]["y_1"]) == 0.0 and float(steps[0]["y_2"]) == 0.0  # y[1] = 0
        for cur, nxt in zip(steps, steps[1:]):
            k = int(cur["k"])
            y = p.step(k, (float(cur["u_1"]), float(cur["u_2"])))
            assert y == (float(nxt["y_1"]), float(nxt["y_2"])), (n, k)
            assert mimo2.yd_next(k) == (float(nxt["yd_1"]), float(nxt["yd_2"])), (n, k)
            checked += 1
    assert checked == 2 * 200


def test_zero_input_from_rest_and_bad_variant():
    # from x = 0 with u = 0 the state stays at rest: y[2] = 0
    p = mimo2.Mimo2Plant()
    assert p.step(1, (0.0, 0.0)) == (0.0, 0.0)
    with pytest.raises(ValueError):
        mimo2.Mimo2Plant("matlab")
