"""navctl-track with the MFAC family (SPEC section 6) as a user runs it: --form pfdl|ffdl|mimo and
their options, the golden values of 6.11, the reductions of 6.8 through the program, the
rejections of 6.7 (exit 2 naming the parameter), divergence (exit 3, reported as (n, k)) and the
m-channel CSV."""
import csv
import subprocess

import pytest

# SPEC 6.11: (options, MSE at n = 10 and 85 for the conventional and the exponential law)
GOLDEN = [
    ("pfdl L=1", ["--form", "pfdl"], (2.1710991058e-02, 3.2637355879e-05), (2.0657738515e-02, 4.2932320534e-07)),
    ("pfdl L=3", ["--form", "pfdl", "--L", "3"], (2.1807372260e-02, 3.5592123122e-05),
     (2.0789198311e-02, 4.0174672175e-07)),
    ("pfdl L=3 eps", ["--form", "pfdl", "--L", "3", "--eps", "1e-5"], (1.9790134890e-02, 7.9407152030e-05),
     (1.9149608879e-02, 4.3119187560e-07)),
    ("ffdl 1,2", ["--form", "ffdl", "--Ly", "1", "--Lu", "2"], (2.1518894838e-02, 3.7147762051e-05),
     (2.0211026454e-02, 4.1907644543e-07)),
    ("ffdl 1,2 eps", ["--form", "ffdl", "--Ly", "1", "--Lu", "2", "--eps", "1e-5"],
     (1.9859823629e-02, 8.1708850036e-05), (1.9207633731e-02, 4.4414560975e-07)),
    ("pfdl q", ["--form", "pfdl", "--q", "0.1"], (2.1966430851e-02, 3.0830460017e-02),
     (2.0895249970e-02, 3.2847387561e-02)),
    ("mimo 2", ["--form", "mimo", "--m", "2"], (3.4468735387e-03, 1.6579502329e-04),
     (3.5301795508e-03, 1.3970315158e-04)),
    ("mimo 2 eps", ["--form", "mimo", "--m", "2", "--eps", "1e-5"], (3.4547697034e-03, 1.6441828582e-04),
     (3.5379590558e-03, 1.3863958698e-04)),
    ("mimo 2 book q", ["--form", "mimo", "--m", "2", "--plant", "mimo2-book", "--q", "0.1"],
     (1.0741135750e-02, 2.0156588799e-03), (1.0927817844e-02, 1.9623365512e-03)),
]


def run(bindir, *args, check_rc=None):
    p = subprocess.run([str(bindir / "navctl-track"), *args], capture_output=True, text=True, timeout=120)
    if check_rc is not None:
        assert p.returncode == check_rc, (p.returncode, p.stdout[-2000:], p.stderr[-2000:])
    return p


def read_csv(path, m=1):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    want = ["iteration", "mse", "max_abs_e"] + ([f"mse_{i}" for i in range(1, m + 1)] if m >= 2 else [])
    assert rows[0] == want
    return [[int(r[0])] + [float(x) for x in r[1:]] for r in rows[1:]]


@pytest.mark.parametrize("name,args,conv,expo", GOLDEN, ids=[g[0] for g in GOLDEN])
def test_golden_values(bindir, tmp_path, name, args, conv, expo):
    for law, want in (("conventional", conv), ("exponential", expo)):
        out = tmp_path / f"{law}.csv"
        run(bindir, *args, "--law", law, "--iterations", "85", "--quiet", "--csv", str(out), check_rc=0)
        m = 2 if "mimo" in name else 1
        rows = read_csv(out, m)
        assert [r[0] for r in rows] == list(range(1, 86))
        for n, w in zip((10, 85), want):
            got = rows[n - 1][1]
            assert abs(got - w) <= 1e-9 * abs(w) + 1e-15, (name, law, n, got, w)


@pytest.mark.parametrize("extra", [[], ["--law", "exponential"], ["--phi1", "-0.4"], ["--eps", "0", "--mu", "0.5",
                                   "--lambda", "0.5"], ["--a-k", "zero", "--plant", "script"],
                                   ["--K", "300", "--rho", "0.3", "--beta", "0.3", "--law", "exponential"]])
def test_reductions_through_the_program(bindir, tmp_path, extra):
    """R1-R3: pfdl L = 1, ffdl (0, 1) and mimo m = 1 give section 1's CSV and trace byte for byte
    (divergence included); R4: --q 0 changes nothing."""
    base_csv, base_tr = tmp_path / "c.csv", tmp_path / "c.tr"
    p = run(bindir, *extra, "--iterations", "6", "--quiet", "--csv", str(base_csv), "--trace", str(base_tr))
    rc = p.returncode
    assert rc in (0, 3)
    for i, form in enumerate((["--form", "pfdl"], ["--form", "ffdl", "--Ly", "0", "--Lu", "1"],
                              ["--form", "mimo", "--m", "1"], ["--form", "pfdl", "--L", "1", "--q", "0"],
                              ["--q", "0"])):
        c, t = tmp_path / f"{i}.csv", tmp_path / f"{i}.tr"
        run(bindir, *form, *extra, "--iterations", "6", "--quiet", "--csv", str(c), "--trace", str(t), check_rc=rc)
        assert c.read_bytes() == base_csv.read_bytes(), form
        assert t.read_bytes() == base_tr.read_bytes(), form


def test_ffdl_0_L_is_pfdl_L(bindir, tmp_path):
    for L in ("2", "4"):
        a, b = tmp_path / "a.csv", tmp_path / "b.csv"
        run(bindir, "--form", "pfdl", "--L", L, "--eps", "1e-5", "--iterations", "5", "--csv", str(a), check_rc=0)
        run(bindir, "--form", "ffdl", "--Ly", "0", "--Lu", L, "--eps", "1e-5", "--iterations", "5", "--csv", str(b),
            check_rc=0)
        assert a.read_bytes() == b.read_bytes()


def test_cfdl_with_q_is_pfdl_with_q(bindir, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    run(bindir, "--q", "0.1", "--iterations", "4", "--csv", str(a), check_rc=0)
    run(bindir, "--form", "pfdl", "--q", "0.1", "--iterations", "4", "--csv", str(b), check_rc=0)
    assert a.read_bytes() == b.read_bytes()
    c = tmp_path / "c.csv"
    run(bindir, "--iterations", "4", "--csv", str(c), check_rc=0)
    assert a.read_bytes() != c.read_bytes()


@pytest.mark.parametrize("args,n,k", [
    (["--form", "pfdl", "--L", "2", "--beta", "1.5"], 5, 51),
    (["--form", "pfdl", "--L", "2", "--rho", "2", "--lambda", "0.1"], 1, 29),
    (["--form", "mimo", "--m", "2", "--law", "exponential", "--rho", "2", "--lambda", "0.1"], 1, 7),
    (["--form", "mimo", "--m", "2", "--plant", "mimo2-book", "--law", "exponential"], 42, 12),
])
def test_divergence_exit_3(bindir, tmp_path, args, n, k):
    out = tmp_path / "d.csv"
    p = run(bindir, *args, "--iterations", "85", "--quiet", "--csv", str(out), check_rc=3)
    assert f"diverged at (n, k) = ({n}, {k})" in p.stderr and "safe command" in p.stderr
    assert f"iterations_done {n - 1} n {n} k {k}" in p.stdout
    m = 2 if "mimo" in args else 1
    rows = read_csv(out, m)
    assert [r[0] for r in rows] == list(range(1, n))  # completed iterations only
    assert "nan" not in out.read_text().lower()


def test_mimo_csv_channels(bindir, tmp_path):
    out = tmp_path / "m.csv"
    p = run(bindir, "--form", "mimo", "--m", "2", "--iterations", "3", "--csv", str(out), check_rc=0)
    assert "mse_1" in p.stdout and "plant mimo2" in p.stdout
    rows = read_csv(out, 2)
    for r in rows:
        # SPEC 6.10: the MSE over all channels is the mean of the per-channel MSEs (one running sum)
        assert abs(r[1] - (r[3] + r[4]) / 2) <= 1e-12 * r[1]
        assert r[2] > 0
    # --plant mimo2 is the default for m = 2
    same = tmp_path / "s.csv"
    run(bindir, "--form", "mimo", "--m", "2", "--plant", "mimo2", "--iterations", "3", "--csv", str(same), check_rc=0)
    assert same.read_bytes() == out.read_bytes()
    book = tmp_path / "b.csv"
    run(bindir, "--form", "mimo", "--m", "2", "--plant", "mimo2-book", "--iterations", "3", "--csv", str(book),
        check_rc=0)
    assert book.read_bytes() != out.read_bytes()


def test_mimo_trace_columns(bindir, tmp_path):
    tr = tmp_path / "t.csv"
    run(bindir, "--form", "mimo", "--m", "2", "--iterations", "1", "--K", "20", "--trace", str(tr), check_rc=0)
    lines = tr.read_text().splitlines()
    assert lines[0] == "iteration,k,y_1,y_2,yd_1,yd_2,u_1,u_2"
    assert len(lines) == 1 + 21
    # SPEC 6.9 sample: u[2] = (4.592859684181e-02, 3.101694055136e-02)
    u = [float(x) for x in lines[2].split(",")[6:8]]
    assert abs(u[0] - 4.592859684181e-02) < 1e-14 and abs(u[1] - 3.101694055136e-02) < 1e-14


def test_explicit_vectors_equal_defaults(bindir, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    run(bindir, "--form", "ffdl", "--Ly", "1", "--Lu", "2", "--iterations", "3", "--csv", str(a), check_rc=0)
    run(bindir, "--form", "ffdl", "--Ly", "1", "--Lu", "2", "--rho-vec", "0.2,0.2,0.2", "--phi-init", "0,0.4,0",
        "--iterations", "3", "--csv", str(b), check_rc=0)
    assert a.read_bytes() == b.read_bytes()
    c, d = tmp_path / "c.csv", tmp_path / "d.csv"
    run(bindir, "--form", "mimo", "--m", "2", "--iterations", "3", "--csv", str(c), check_rc=0)
    run(bindir, "--form", "mimo", "--m", "2", "--Phi1=0.4,0,0,0.4", "--iterations", "3", "--csv", str(d), check_rc=0)
    assert c.read_bytes() == d.read_bytes()
    e = tmp_path / "e.csv"
    run(bindir, "--form", "mimo", "--m", "2", "--phi-max", "0.3", "--iterations", "3", "--csv", str(e), check_rc=0)
    assert e.read_bytes() != c.read_bytes()


@pytest.mark.parametrize("args,needle", [
    (["--form", "kfdl"], "form"),
    (["--form", "pfdl", "--L", "0"], "L"),
    (["--form", "pfdl", "--L", "9"], "L"),
    (["--form", "pfdl", "--L", "-1"], "L"),
    (["--form", "pfdl", "--L", "2.5"], "L"),
    (["--form", "ffdl", "--Ly", "5"], "Ly"),
    (["--form", "ffdl", "--Lu", "0"], "Lu"),
    (["--form", "ffdl", "--Lu", "5"], "Lu"),
    (["--form", "mimo", "--m", "0"], "m"),
    (["--form", "mimo", "--m", "5"], "m"),
    (["--form", "pfdl", "--L", "2", "--rho-vec", "0.2"], "rho_vec"),
    (["--form", "pfdl", "--L", "2", "--rho-vec", "0,0.2"], "rho_vec"),
    (["--form", "pfdl", "--L", "2", "--rho-vec", "0.2,-1"], "rho_vec"),
    (["--form", "pfdl", "--rho-vec", "nan"], "rho_vec"),
    (["--form", "pfdl", "--rho-vec", "0.2,"], "rho_vec"),
    (["--form", "ffdl", "--Ly", "1", "--Lu", "1", "--rho-vec", "0.2,0"], "rho_vec"),
    (["--form", "ffdl", "--Ly", "1", "--Lu", "1", "--phi-init", "0.4,0"], "phi_init"),
    (["--form", "pfdl", "--phi-init", "0"], "phi_init"),
    (["--form", "pfdl", "--L", "3", "--phi-init", "0.4,0"], "phi_init"),
    (["--form", "pfdl", "--phi-init", "inf"], "phi_init"),
    (["--form", "mimo", "--m", "2", "--Phi1", "0.4,0,0"], "Phi1"),
    (["--form", "mimo", "--m", "2", "--Phi1", "0.4,0.1,0.1,0"], "Phi1"),
    (["--form", "mimo", "--m", "2", "--phi-max", "0.01"], "phi_max"),
    (["--form", "mimo", "--m", "2", "--phi-max", "nan"], "phi_max"),
    (["--form", "pfdl", "--q", "-0.01"], "q"),
    (["--form", "mimo", "--m", "2", "--q", "0.26"], "q"),
    (["--q", "0.3"], "q"),
    # parameters of another form (SPEC 6.7)
    (["--form", "ffdl", "--L", "2"], "L"),
    (["--form", "mimo", "--L", "1"], "L"),
    (["--form", "pfdl", "--Ly", "0"], "Ly"),
    (["--form", "mimo", "--Lu", "1"], "Lu"),
    (["--form", "pfdl", "--m", "1"], "m"),
    (["--L", "2"], "L"),
    (["--form", "mimo", "--rho-vec", "0.2"], "rho_vec"),
    (["--form", "mimo", "--phi-init", "0.4"], "phi_init"),
    (["--form", "pfdl", "--Phi1", "0.4"], "Phi1"),
    (["--form", "ffdl", "--phi-max", "1"], "phi_max"),
    (["--phi-max", "1"], "phi_max"),
    # section 1's parameters keep their rules in every form
    (["--form", "mimo", "--m", "2", "--eta", "0"], "eta"),
    (["--form", "ffdl", "--phi1", "0"], "phi1"),
    (["--form", "pfdl", "--K", "1"], "K"),
    # plants
    (["--form", "mimo", "--m", "3"], "plant"),
    (["--form", "mimo", "--m", "2", "--plant", "paper"], "plant"),
    (["--form", "pfdl", "--plant", "mimo2"], "plant"),
    (["--plant", "mimo2"], "plant"),
    (["--form", "mimo", "--m", "1", "--plant", "mimo2-book"], "plant"),
    (["--form", "mimo", "--m", "2", "--a-k", "hou"], "--a-k"),
    (["--form", "pfdl", "--L"], "missing value"),
])
def test_rejections_exit_2(bindir, args, needle):
    p = run(bindir, *args, check_rc=2)
    first = p.stderr.splitlines()[0]
    assert needle in first, first


def test_help_lists_family_options(bindir):
    p = run(bindir, "--help", check_rc=0)
    for opt in ("--form", "--L", "--Ly", "--Lu", "--m", "--rho-vec", "--phi-init", "--Phi1", "--phi-max", "--q",
                "mimo2", "mimo2-book", "mse_1"):
        assert opt in p.stdout


def test_family_runs_identical_bits(bindir, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    for f in (a, b):
        run(bindir, "--form", "mimo", "--m", "2", "--law", "exponential", "--q", "0.05", "--iterations", "10",
            "--csv", str(f), check_rc=0)
    assert a.read_bytes() == b.read_bytes()
