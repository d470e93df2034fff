"""Size, stack and instruction table of the MCU targets (issue 10; built by `make cross`).

Per target (mk/cross.mk writes their list to $(BUILD)/cross/targets.json):
- flash = text + data and RAM = data + bss of the core and loop objects compiled at the
  default capacities ($(BUILD)/cross/<target>/size/obj), and the size of the caller-owned
  state (node_t with its tracker, apf_t, pm_t, a full source buffer) from sizes.o;
- stack of one step: painted (the benchmark image fills the free stack with a pattern, makes
  one call, finds the deepest changed word) beside the static figure, the deepest call chain
  of -fstack-usage frames from -fcallgraph-info (library calls such as libm not included);
- instructions per tracker step (mfac_step, both laws, K = 500 or the image's smaller K) and per
  planner step (apf_step, exp_vt in 3D, 16 and 256 sources) from the benchmark image under
  qemu -icount shift=0: one instruction is one virtual nanosecond, so the board's tick counter
  gives instructions = ticks * 1e9 / f (RISC-V: minstret, exact).

`run(bin_dir)` is the hook of tools/bench/run.py (bin_dir = $(BUILD)/host/bin).
"""
import argparse
import json
import pathlib
import re
import shlex
import subprocess
import sys

BUDGET_FLASH_M4F = 16 * 1024
BUDGET_STACK = 1024
BUDGET_TRACK_M4F = 1000
STEP_FUNCS = ("mfac_step", "node_step", "apf_step", "mfacf_step")
# The MFAC family (SPEC 6) lives in its own objects (and the tasks' glue to it: the tracking
# task's firmware/loop/node_family.c, the navigation's node_nav_family.c, reached only through
# node_nav_config_t.ctrl): an image with the compact form only links none of them, so the
# core+loop budget figure leaves them out and the family gets its own table.
FAMILY_OBJS = ("mfacf.o", "mfacf_siso.o", "mfacf_mimo.o", "node_family.o", "node_nav_family.o")


def _tool(cc: str, name: str) -> str:
    return cc[: -len("gcc")] + name if cc.endswith("gcc") else name


def _sizes(tool: str, objs: list) -> tuple:
    """Berkeley size of the objects: (text, data, bss) summed."""
    out = subprocess.run([tool] + [str(o) for o in objs], check=True, capture_output=True,
                         text=True).stdout.splitlines()
    t = d = b = 0
    for ln in out[1:]:
        f = ln.split()
        t, d, b = t + int(f[0]), d + int(f[1]), b + int(f[2])
    return t, d, b


def _state_sizes(nm: str, obj: pathlib.Path) -> dict:
    out = subprocess.run([nm, "-S", str(obj)], check=True, capture_output=True,
                         text=True).stdout.splitlines()
    res = {}
    for ln in out:
        f = ln.split()
        if len(f) == 4 and f[3].startswith("navctl_sizeof_"):
            res[f[3][len("navctl_sizeof_"):]] = int(f[1], 16)
    return res


_SEC1 = re.compile(r"^ (\S+)\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S+\.o)$")
_SEC2 = re.compile(r"^\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S+\.o)$")
_FLASH = (".text", ".rodata", ".srodata", ".data", ".sdata")
_RAM = (".data", ".sdata", ".bss", ".sbss", "COMMON")


def _linked_sizes(t: dict, objs: list, work: pathlib.Path) -> dict:
    """Links every global symbol of the core and loop objects with --gc-sections (the whole
    public API kept, unreachable code dropped; nmath.o only supplies what they call) and sums, from the map, the kept input sections per object:
    {"flash": .., "ram": .., "math_flash": ..} (math = nmath.o, counted apart like libm)."""
    api = [str(o) for o in objs if not str(o).endswith("/nmath.o")]
    nm = subprocess.run([_tool(t["cc"], "nm"), "-g", "--defined-only"] + api,
                        check=True, capture_output=True, text=True).stdout.splitlines()
    syms = sorted({f[2] for f in (ln.split() for ln in nm) if len(f) == 3 and f[1] in "TDRB"})
    elf, mp = work / "size.elf", work / "size.map"
    cmd = ([t["cc"]] + shlex.split(t["ldflags"]) + ["-nostartfiles", "-Wl,--gc-sections",
           "-Wl,--entry=" + syms[0], "-Wl,-Map=" + str(mp)] + ["-Wl,-u," + x for x in syms] +
           [str(o) for o in objs] + ["-lm", "-o", str(elf)])
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    res = {"flash": 0, "ram": 0, "math_flash": 0}
    lines = mp.read_text().splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("Linker script and memory map"))
    pending = None
    for ln in lines[start:]:
        m = _SEC1.match(ln)
        if m:
            sec, size, obj = m.group(1), int(m.group(3), 16), m.group(4)
        else:
            m2 = _SEC2.match(ln) if pending else None
            if not m2:
                pending = ln[1:] if ln.startswith(" .") and len(ln.split()) == 1 else None
                continue
            sec, size, obj = pending, int(m2.group(2), 16), m2.group(3)
        pending = None
        if "/size/obj/firmware/" not in obj:
            continue
        key = "math_flash" if obj.endswith("/nmath.o") else "flash"
        if sec.startswith(_FLASH):
            res[key] += size
        if sec.startswith(_RAM) and key == "flash":
            res["ram"] += size
    return res


_NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
_EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
_BYTES = re.compile(r"\\n(\d+) bytes \((static|dynamic[^)]*)\)")


def _static_stack(ci_files: list) -> dict:
    """Deepest chain of stack frames from each step function (-fcallgraph-info=su)."""
    frame, calls, dynamic = {}, {}, set()
    for ci in ci_files:
        for m in _NODE.finditer(ci.read_text()):
            b = _BYTES.search(m.group(2))
            if b:
                frame[m.group(1)] = int(b.group(1))
                if b.group(2) != "static":
                    dynamic.add(m.group(1))
        for m in _EDGE.finditer(ci.read_text()):
            calls.setdefault(m.group(1), set()).add(m.group(2))
    memo = {}

    def worst(f, seen):
        if f in memo:
            return memo[f]
        if f not in frame or f in seen:  # library function (or recursion): not counted
            return 0, f not in frame
        best, lib = 0, False
        for c in calls.get(f, ()):
            w, l2 = worst(c, seen | {f})
            lib = lib or l2
            best = max(best, w)
        memo[f] = (frame[f] + best, lib)
        return memo[f]

    return {f: worst(f, frozenset()) for f in STEP_FUNCS if f in frame}


def _run_bench(target: dict, elf: pathlib.Path, timeout: int = 600) -> dict:
    cmd = shlex.split(target["qemu"]) + ["-icount", "shift=0", "-kernel", str(elf)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError(f"{elf}: exit {p.returncode}: {p.stdout[-400:]}{p.stderr[-400:]}")
    res = {"bench": {}, "stack": {}, "size": {}}
    scale = 1.0
    for ln in (p.stdout + p.stderr).splitlines():  # qemu writes semihosting output to stderr
        f = ln.split()
        if not f or f[0].startswith("#"):
            continue
        if f[0] == "CLOCK":
            scale = 1.0 if f[1] == "instret" else 1e9 / float(f[2])
            res["clock"] = f[1]
        elif f[0] == "BENCH":
            res["bench"][f[1]] = float(f[2]) * scale / float(f[3])
        elif f[0] == "STACK":
            res["stack"][f[1]] = int(f[2])
        elif f[0] == "SIZE":
            res["size"][f[1]] = int(f[2])
    return res


def _mark(ok: bool) -> str:
    return "" if ok else " (over budget)"


def table(cross: pathlib.Path, size_only: bool = False, flash_budget: int = BUDGET_FLASH_M4F,
          stack_budget: int = BUDGET_STACK) -> int:
    """Prints the tables; returns the number of figures over their budget (flash: m4f, the
    core and loop of its image; painted stack per step: every target; tracker step: m4f)."""
    global BUDGET_FLASH_M4F, BUDGET_STACK
    BUDGET_FLASH_M4F, BUDGET_STACK = flash_budget, stack_budget
    tj = cross / "targets.json"
    if not tj.exists():
        print(f"## MCU targets: {tj} missing; run `make cross` first")
        return 1
    targets = {k: v for k, v in json.loads(tj.read_text()).items() if k != "_"}
    over = 0
    rows, irows = [], []
    for name, t in targets.items():
        d = cross / name / "size" / "obj"
        if t.get("size_objs"):  # the core and loop objects of the target's image (its tasks)
            all_objs = [pathlib.Path(o) for o in t["size_objs"].split()]
        else:
            all_objs = sorted((d / "firmware" / "core").glob("*.o")) + sorted((d / "firmware" / "loop").glob("*.o"))
        objs = [o for o in all_objs if o.name not in FAMILY_OBJS]
        fam = [d / "firmware" / "core" / n for n in FAMILY_OBJS if (d / "firmware" / "core" / n).exists()]
        text, data, bss = _sizes(_tool(t["cc"], "size"), [o for o in objs if o.name != "nmath.o"])
        linked = _linked_sizes(t, objs, cross / name / "size")
        st = _state_sizes(_tool(t["cc"], "nm"), d / "tests" / "target" / "sizes.o")
        ss = _static_stack(sorted(d.glob("firmware/**/*.ci")))
        flash = linked["flash"]
        if name == "m4f" and flash >= BUDGET_FLASH_M4F:
            over += 1
        if flash >= BUDGET_FLASH_M4F and name == "m4f":
            print(f"{name}: flash {flash} B over its budget of {BUDGET_FLASH_M4F} B", file=sys.stderr)
        row = {"name": name, "t": t, "flash": flash, "ram": linked["ram"], "state": st, "ss": ss,
               "math": linked["math_flash"], "objects": text + data}
        if fam:
            per = {}
            for o in fam:
                ft, fd, _ = _sizes(_tool(t["cc"], "size"), [o])
                per[o.name] = ft + fd
            with_fam = _linked_sizes(t, objs + fam, cross / name / "size")
            row["family"] = {"objects": per, "linked": with_fam["flash"] - flash,
                             "math": with_fam["math_flash"] - linked["math_flash"]}
        if not size_only:
            b = _run_bench(t, cross / name / "bench" / "bench.elf")
            row["b"] = b
            worst_paint = max(b["stack"].values())
            if worst_paint >= BUDGET_STACK:
                over += 1
                print(f"{name}: painted stack {worst_paint} B over its budget of {BUDGET_STACK} B",
                      file=sys.stderr)
            if name == "m4f" and max(b["bench"]["tracker_conventional"],
                                     b["bench"]["tracker_exponential"]) >= BUDGET_TRACK_M4F:
                over += 1
        rows.append(row)

    math = next(iter(targets.values()))["bench_math"] if targets else "libm"
    print("## MCU targets: size and stack (core + loop, default capacities; -Os; "
          f"math: {math})")
    print()
    print("| target | board | real | tasks | flash text+data (B) | + nmath (B) | RAM data+bss (B) | "
          "node_t (B) | apf_t + pm_t (B) | 256 sources (B) | stack/step painted (B) | "
          "stack static chain (B) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        st, ss = r["state"], r["ss"]
        budget = f" / {BUDGET_FLASH_M4F}" if r["name"] == "m4f" else ""
        static = ", ".join(f"{f.split('_')[0]} {v[0]}{'+lib' if v[1] else ''}" for f, v in ss.items())
        if "b" in r:
            s = r["b"]["stack"]
            paint = (f"{max(s.values())} / {BUDGET_STACK}{_mark(max(s.values()) < BUDGET_STACK)}"
                     f" (mfac {max(s.get('mfac_step_conventional', 0), s.get('mfac_step_exponential', 0))},"
                     f" node {s.get('node_step', 0)}, apf {s.get('apf_step_256', 0)})")
        else:
            paint = "(make bench-cross)"
        print(f"| {r['name']} | {r['t']['board']} | {r['t']['real']} | {r['t'].get('tasks', '-')} | {r['flash']}{budget}"
              f"{_mark(not (r['name'] == 'm4f' and r['flash'] >= BUDGET_FLASH_M4F))} | "
              f"{r['math'] if r['math'] else '-'} | {r['ram']} | "
              f"{st.get('node_t', 0)} | {st.get('apf_t', 0) + st.get('pm_t', 0)} | "
              f"{st.get('apf_sources', 0)} | {paint} | {static} |")
    print()
    print("flash/RAM: the core and loop code and data of the target's image (its tasks: an "
          "image without nav has the navigation task compiled out; status texts compact, the "
          "MCU default) kept when every public function is "
          "linked with --gc-sections (all those objects before that, nmath.o apart: "
          + ", ".join(f"{r['name']} {r['objects']}" for r in rows) + " B); the math library "
          "comes on top: libm (not counted) or the portable nmath (its column: the functions "
          "of this precision that the core calls). The core and loop have no static state: "
          "all RAM is caller-owned; node_t holds the tracker (MFAC_K_CAPACITY 1024). "
          "Painted stack: deepest of one "
          "mfac_step, one node_step (a state in, a command out) and one apf_step with 256 "
          "sources. Static chain: deepest sum of -fstack-usage frames below each step function "
          "(+lib: calls into libm/libc not counted).")
    if any("family" in r for r in rows):
        print()
        print("## MFAC family (SPEC 6): flash per form (-Os, default capacities; not in the core+loop "
              "figure above)")
        print()
        print("| target | common: mfacf.o (B) | pfdl/ffdl step: mfacf_siso.o (B) | mimo step: "
              "mfacf_mimo.o (B) | pfdl or ffdl (B) | mimo (B) | whole family linked (B) | mfacf_t (B) |")
        print("| --- | --- | --- | --- | --- | --- | --- | --- |")
        for r in rows:
            f = r.get("family")
            if not f:
                continue
            o = f["objects"]
            c, si, mi = o.get("mfacf.o", 0), o.get("mfacf_siso.o", 0), o.get("mfacf_mimo.o", 0)
            print(f"| {r['name']} | {c} | {si} | {mi} | {c + si} | {c + mi} | {f['linked']} | "
                  f"{r['state'].get('mfacf_t', 0)} |")
        print()
        print("per form: the common object (configuration, ILC memory and Q-filter, metrics, learned "
              "state, actuator limit, texts) plus the form's step object, text+data; linked: what every "
              "public family function adds to the core+loop image with --gc-sections (the compact form's "
              "mfac_validate and navctl_mse are shared). mfacf_t holds m*(K+2) values of each ILC array "
              "for m = 4 (MFACF_K_CAPACITY = MFAC_K_CAPACITY).")
    if size_only:
        return over
    print()
    print("## MCU targets: instructions per step (qemu -icount shift=0)")
    print()
    print("| target | real | tracker conventional | tracker exponential | planner 16 sources | "
          "planner 256 sources | counter |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        b = r["b"]["bench"]
        tb = f" / {BUDGET_TRACK_M4F}" if r["name"] == "m4f" else ""
        tc, te = b["tracker_conventional"], b["tracker_exponential"]
        print(f"| {r['name']} | {r['t']['real']} | {tc:.0f}{tb}{_mark(not (tb and tc >= BUDGET_TRACK_M4F))} | "
              f"{te:.0f}{tb}{_mark(not (tb and te >= BUDGET_TRACK_M4F))} | {b['planner_16']:.0f} | "
              f"{b['planner_256']:.0f} | {r['b'].get('clock', '?')} (K {r['b']['size'].get('K', '?')}) |")
    print()
    print("tracker: mfac_step per step (the experiment loop with the controller minus the same "
          "loop replaying its commands; mfac_end_iteration excluded). planner: apf_step, "
          "exp_vt, 3D, every source within Po. ticks: SysTick (Cortex-M) at the board's clock, "
          "1 instruction = 1 ns under -icount shift=0; instret: minstret (RISC-V).")
    print(f"budgets: {'all met' if over == 0 else f'{over} over budget'}")
    return over


def run(bin_dir: pathlib.Path) -> None:
    """tools/bench/run.py hook: prints the table for $(BUILD) = bin_dir/../.."""
    cross = pathlib.Path(bin_dir).resolve().parent.parent / "cross"
    table(cross)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cross", type=pathlib.Path, default=pathlib.Path("build/cross"))
    ap.add_argument("--size-only", action="store_true")
    ap.add_argument("--strict", action="store_true", help="exit 1 when a figure is over budget")
    ap.add_argument("--flash-budget", type=int, default=BUDGET_FLASH_M4F,
                    help="M4F core+loop flash budget in bytes (default %(default)s)")
    ap.add_argument("--stack-budget", type=int, default=BUDGET_STACK,
                    help="painted stack per step budget in bytes (default %(default)s)")
    a = ap.parse_args()
    over = table(a.cross, a.size_only, a.flash_budget, a.stack_budget)
    return 1 if (a.strict and over) else 0


if __name__ == "__main__":
    sys.exit(main())
