"""Zero heap allocations per step after start-up (issue 6, item 2): navctl-node under an
interposed allocator (tests/sil/alloc_count.c, built by mk/alloc_count.mk) makes exactly as many
malloc/calloc/realloc/free calls in a 10,000-step run as in a 1,000-step run; and valgrind
memcheck finds no error and no leak in the node during a SIL run (real-time mode and a
learned-state save included, so that their code is checked too)."""
import pathlib
import shutil

import pytest

from conftest import environment_missing

from sil import track


pytestmark = pytest.mark.usefixtures("need_netns")  # tests/conftest.py


def alloc_lib(bindir: pathlib.Path) -> pathlib.Path:
    lib = bindir.parent / "lib" / "alloc_count.so"
    if not lib.is_file():
        pytest.fail(f"{lib} missing (make builds it: mk/alloc_count.mk)")
    return lib


def counted_run(bindir, tmp_path, steps):
    """One SIL run of `steps` lockstep steps (K = 500) under the allocation counter."""
    out = tmp_path / f"run{steps}"
    counts = tmp_path / f"alloc{steps}.txt"
    exp = track.effective({}, {"iterations": steps // 500, "plant_impl": "c"})
    prefix = ["env", f"LD_PRELOAD={alloc_lib(bindir)}", f"NAVCTL_ALLOC_OUT={counts}"]
    m = track.run_experiment(exp, out, bindir, node_prefix=prefix)
    assert m["exit_code"] == 0, m.get("summary")
    assert len(m["mse"]) == steps // 500
    words = counts.read_text().split()
    return {words[i]: int(words[i + 1]) for i in range(0, len(words), 2)}


def test_allocations_do_not_grow_with_steps(bindir, tmp_path):
    short = counted_run(bindir, tmp_path, 1000)
    long = counted_run(bindir, tmp_path, 10000)
    assert short["malloc"] > 0  # the counter really was interposed (LCM allocates at set-up)
    assert long == short, f"allocations grew with the run: 1,000 steps {short}, 10,000 {long}"


def test_valgrind_memcheck_on_the_node_during_a_sil_run(bindir, tmp_path):
    if shutil.which("valgrind") is None:
        environment_missing("valgrind is not installed")
    vlog = tmp_path / "valgrind.txt"
    prefix = ["valgrind", "--error-exitcode=99", "--leak-check=full",
              "--errors-for-leak-kinds=definite,indirect", f"--log-file={vlog}"]
    exp = track.effective({}, {"K": 50, "iterations": 3, "plant_impl": "c", "period_us": 2000,
                               "save_state": str(tmp_path / "learned.nvmf")})
    m = track.run_experiment(exp, tmp_path / "run", bindir, node_prefix=prefix)
    text = vlog.read_text()
    assert m["exit_code"] == 0, (m.get("summary"), text[-3000:])  # 99 = valgrind found errors
    assert "ERROR SUMMARY: 0 errors" in text
    assert "definitely lost: 0 bytes" in text or "no leaks are possible" in text
    assert m["mse"] == track.run_experiment(
        track.effective({}, {"K": 50, "iterations": 3, "plant_impl": "c"}),
        tmp_path / "plain", bindir)["mse"]  # same bits under valgrind
    assert (tmp_path / "learned.nvmf").stat().st_size > 0
