"""navctl-track as a user runs it: options, exit codes, golden values, CSV format."""
import csv
import subprocess

import pytest

GOLDEN = {  # SPEC section 1: MSE at n = 10 and n = 85, alpha = 1
    "conventional": (2.1710991058e-02, 3.2637355879e-05),
    "exponential": (2.0657738515e-02, 4.2932320534e-07),
}


def run(bindir, *args, check_rc=None):
    p = subprocess.run([str(bindir / "navctl-track"), *args], capture_output=True, text=True, timeout=120)
    if check_rc is not None:
        assert p.returncode == check_rc, (p.returncode, p.stdout[-2000:], p.stderr[-2000:])
    return p


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["iteration", "mse", "max_abs_e"]
    return [(int(r[0]), float(r[1]), float(r[2])) for r in rows[1:]]


@pytest.mark.parametrize("law", ["conventional", "exponential"])
def test_golden_values_via_csv(bindir, tmp_path, law):
    out = tmp_path / "t.csv"
    run(bindir, "--iterations", "85", "--csv", str(out), "--law", law, "--quiet", check_rc=0)
    rows = read_csv(out)
    assert [r[0] for r in rows] == list(range(1, 86))
    for n, want in zip((10, 85), GOLDEN[law]):
        got = rows[n - 1][1]
        assert abs(got - want) <= 1e-9 * abs(want) + 1e-15, (law, n, got, want)


def test_csv_has_17_significant_digits(bindir, tmp_path):
    out = tmp_path / "t.csv"
    run(bindir, "--csv", str(out), "--iterations", "2", check_rc=0)
    line = out.read_text().splitlines()[1]
    # %.17g round-trips: the text parses back to the same double and re-prints identically
    mse = line.split(",")[1]
    assert float(mse) == float(repr(float(mse)))
    assert len(mse.replace(".", "").replace("-", "").split("e")[0].lstrip("0")) >= 15


def test_options_any_order_and_equals_form(bindir, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    run(bindir, "--law", "exponential", "--alpha", "0.5", "--iterations", "3", "--csv", str(a), check_rc=0)
    run(bindir, f"--csv={b}", "--iterations=3", "--alpha=0.5", "--law=exponential", check_rc=0)
    assert a.read_bytes() == b.read_bytes()


def test_two_runs_identical_bits(bindir, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    for f in (a, b):
        run(bindir, "--law", "exponential", "--iterations", "20", "--csv", str(f), check_rc=0)
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.parametrize("law", ["conventional", "exponential"])
def test_hou_diverges_exit_3(bindir, tmp_path, law):
    out = tmp_path / "t.csv"
    p = run(bindir, "--a-k", "hou", "--law", law, "--csv", str(out), check_rc=3)
    assert "diverged" in p.stderr and "safe command" in p.stderr
    assert "nan" not in p.stdout.lower()
    rows = read_csv(out)  # only completed iterations, all finite
    assert all(r[1] == r[1] and r[1] != float("inf") for r in rows)


def test_diverge_limit_is_a_parameter(bindir):
    # a tiny limit ends the paper's (convergent) run as diverged in the first iteration
    p = run(bindir, "--diverge-limit", "0.01", check_rc=3)
    assert "diverged at iteration 1" in p.stderr


@pytest.mark.parametrize("args,needle", [
    (["--eta", "0"], "eta"),
    (["--rho", "-1"], "rho"),
    (["--mu", "nan"], "--mu"),
    (["--phi1", "0"], "phi1"),
    (["--K", "1"], "K"),
    (["--K", "100000"], "K"),
    (["--alpha", "1e400"], "--alpha"),
    (["--law", "fancy"], "law"),
    (["--a-k", "const:"], "--a-k"),
    (["--plant", "matlab"], "--plant"),
    (["--iterations", "0"], "--iterations"),
    (["--bogus"], "unknown option"),
    (["--alpha"], "missing value"),
])
def test_bad_options_exit_2(bindir, args, needle):
    p = run(bindir, *args, check_rc=2)
    assert needle in p.stderr


def test_help_and_version(bindir, root):
    p = run(bindir, "--help", check_rc=0)
    for opt in ("--law", "--alpha", "--eta", "--rho", "--lambda", "--mu", "--beta", "--phi1", "--eps",
                "--K", "--iterations", "--a-k", "--plant", "--diverge-limit", "--csv"):
        assert opt in p.stdout
    p = run(bindir, "--version", check_rc=0)
    assert p.stdout.strip() == "navctl-track " + (root / "VERSION").read_text().strip()


def test_script_plant_and_const_ak_change_results(bindir, tmp_path):
    base, script, const = (tmp_path / n for n in ("a.csv", "b.csv", "c.csv"))
    run(bindir, "--iterations", "2", "--csv", str(base), check_rc=0)
    run(bindir, "--iterations", "2", "--csv", str(script), "--plant", "script", check_rc=0)
    run(bindir, "--iterations", "2", "--csv", str(const), "--a-k", "const:0.05", check_rc=0)
    assert read_csv(base) != read_csv(script)
    assert read_csv(base) != read_csv(const)
    # zero equals paper for K = 500 (a(k) = 0.1*round(k/500) is 0 for k < 250)
    zero = tmp_path / "z.csv"
    run(bindir, "--iterations", "2", "--csv", str(zero), "--a-k", "zero", check_rc=0)
    assert zero.read_bytes() == base.read_bytes()


def test_embed_example_learns(bindir):
    p = subprocess.run([str(bindir / "example-embed")], capture_output=True, text=True, timeout=30)
    assert p.returncode == 0
    mses = [float(l.split()[3]) for l in p.stdout.splitlines()]
    assert len(mses) == 20 and mses[-1] < mses[0] / 100


def test_readme_example_is_the_built_file(root):
    text = (root / "README.md").read_text()
    src = (root / "firmware" / "examples" / "embed_tracker.c").read_text()
    assert src.strip() in text, "README's embedding example differs from firmware/examples/embed_tracker.c"
