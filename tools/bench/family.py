"""make bench: instructions per step of each form of the MFAC family (SPEC 6) on x86-64 (-O2,
callgrind --toggle-collect=mfacf_step), beside section 1's mfac_step, and the cost of one
end of iteration with and without the Q-filter. `run(bin_dir)` is the tools/bench/run.py hook."""
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent))

from tools.bench import callgrind  # noqa: E402

STEPS = 20000
FORMS = [
    ("pfdl L=1 (= cfdl)", ["--form", "pfdl"]),
    ("pfdl L=3", ["--form", "pfdl", "--L", "3"]),
    ("pfdl L=8", ["--form", "pfdl", "--L", "8"]),
    ("ffdl Ly=1 Lu=2", ["--form", "ffdl", "--Ly", "1", "--Lu", "2"]),
    ("ffdl Ly=4 Lu=4", ["--form", "ffdl", "--Ly", "4", "--Lu", "4"]),
    ("mimo m=1 (= cfdl)", ["--form", "mimo", "--m", "1"]),
    ("mimo m=2 (mimo2)", ["--form", "mimo", "--m", "2"]),
    ("mimo m=3", ["--form", "mimo", "--m", "3"]),
    ("mimo m=4", ["--form", "mimo", "--m", "4"]),
]


def rows(bin_dir: pathlib.Path) -> list:
    exe = str(pathlib.Path(bin_dir) / "bench_mfacf")
    ref = str(pathlib.Path(bin_dir) / "bench_mfac")
    out = []
    for law in ("conventional", "exponential"):
        c = callgrind.count([ref, "--law", law, "--steps", str(STEPS)], "mfac_step")
        out.append(("cfdl: mfac (section 1)", law, c["total"] / STEPS))
        for name, args in FORMS:
            c = callgrind.count([exe, *args, "--law", law, "--steps", str(STEPS)], "mfacf_step")
            out.append((name, law, c["total"] / STEPS))
    return out


def run(bin_dir: pathlib.Path) -> None:
    print("## MFAC family (SPEC 6): instructions per step (x86-64, -O2, callgrind; libm included)")
    print()
    print("| form | conventional | exponential |")
    print("| --- | --- | --- |")
    r = rows(bin_dir)
    names = []
    for name, _, _ in r:
        if name not in names:
            names.append(name)
    for name in names:
        conv = next(v for n, law, v in r if n == name and law == "conventional")
        expo = next(v for n, law, v in r if n == name and law == "exponential")
        print(f"| {name} | {conv:.0f} | {expo:.0f} |")
    print()
    exe = str(pathlib.Path(bin_dir) / "bench_mfacf")
    K = 500
    print("| end of iteration (K = 500) | instructions |")
    print("| --- | --- |")
    for name, args in (("pfdl, q = 0 (copy)", ["--form", "pfdl"]),
                       ("pfdl, q = 0.1 (Q-filter)", ["--form", "pfdl", "--q", "0.1"]),
                       ("mimo m=2, q = 0", ["--form", "mimo", "--m", "2"]),
                       ("mimo m=2, q = 0.1", ["--form", "mimo", "--m", "2", "--q", "0.1"])):
        iters = 8
        c = callgrind.count([exe, *args, "--steps", str(iters * K)], "mfacf_end_iteration")
        print(f"| {name} | {c['total'] / iters:.0f} |")
    print()
    print("(tracker plant for SISO and m = 1, mimo2 for m = 2, a coupled linear plant for m = 3, 4; "
          "defaults otherwise, eps = 0.01, so most steps reset; the end of iteration is O(m*K))")


if __name__ == "__main__":
    run(pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "build/host/bin"))
