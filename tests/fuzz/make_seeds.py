"""Writes the seed corpus of the fuzz targets (deterministic): python3 tests/fuzz/make_seeds.py."""
import json
import pathlib
import random

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent.parent


def write(target: str, name: str, data: bytes) -> None:
    d = HERE / "corpus" / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data)


def main() -> None:
    rng = random.Random(20261213)
    scenarios = sorted((ROOT / "sil" / "scenarios").glob("*.json"))
    for p in scenarios:
        text = p.read_text()
        write("scenario", p.stem, text.encode())
        write("json", p.stem, text.encode())
    base = json.loads((ROOT / "sil" / "scenarios" / "concave.json").read_text())
    variants = {
        "missing-goal": {k: v for k, v in base.items() if k != "goal"},
        "unknown-key": {**base, "colour": "red"},
        "dim-mismatch": {**base, "start": [4, 4, 0]},
        "bad-gain": {**base, "planner": {**base["planner"], "Po": -1}},
        "start-on-point": {**base, "start": base["points"][0]},
        "cylinders-in-2d": {**base, "cylinders": [[1, 1, 1, 0, 1]]},
    }
    for name, obj in variants.items():
        write("scenario", name, json.dumps(obj).encode())
    for name, text in {"nan": '{"a": NaN}', "trunc": '{"name": "x", "dim": 2, "start": [1,',
                       "deep": "[" * 2000 + "]" * 2000, "dupkey": '{"a": 1, "a": 2}',
                       "escapes": '["\\u00e9\\n\\t\\"", -0.0, 1e308, 1e-320, 123456789012345678901234567890]',
                       "bom": "\ufeff{}", "empty": ""}.items():
        write("json", name, text.encode())
        write("scenario", "json-" + name, text.encode())
    for i in range(24):
        write("tracker", f"random-{i:02d}", bytes(rng.randrange(256) for _ in range(rng.randrange(8, 600))))
        write("planner", f"random-{i:02d}", bytes(rng.randrange(256) for _ in range(rng.randrange(8, 600))))
    for i in range(16):
        write("learned", f"random-{i:02d}", bytes(rng.randrange(256) for _ in range(rng.randrange(4, 400))))
        write("can_node", f"random-{i:02d}", bytes(rng.randrange(256) for _ in range(rng.randrange(8, 800))))
    write("learned", "unchanged", bytes([10, 1, 1, 255]))              # the saved state must load
    write("learned", "one-flip", bytes([10, 0, 0, 200, 0, 20, 1]))     # one byte changed: refused
    # plant answers only (op 96..223, y small): a run that completes
    write("can_node", "answers", bytes([2, 0, 0]) + bytes([100, 170, 0, 8] * 200))
    # defaults, then a long run of plausible steps (selector >= 160: small values)
    write("tracker", "defaults-long", bytes([0, 1, 20]) + bytes([2, 170, 0, 16] * 300))
    write("planner", "defaults-moving", bytes([3, 0, 0, 30]) + bytes([170, 0, 4] * 6) + bytes([1] * 60))
    family_seeds()
    can_seg_seeds()


def can_seg_seeds() -> None:
    """fuzz_can_seg: random frames, and whole messages of every size with each harm (none,
    a part lost, a part repeated, two parts swapped; fuzz_can_seg.c's op 128..191)."""
    rng = random.Random(20261218)
    for i in range(8):
        write("can_seg", f"random-{i:02d}", bytes(rng.randrange(256) for _ in range(rng.randrange(8, 900))))
    for harm in range(4):
        ops = b""
        for n in (0, 1, 7, 8, 13, 14, 62, 63, 64):
            ops += bytes([130, n % 6, n]) + bytes(rng.randrange(256) for _ in range(n))
            ops += bytes([(rng.randrange(64) << 2) | harm])
        write("can_seg", f"whole-harm{harm}", ops)
    write("can_seg", "flush-whole", bytes([195, 1, 64]) + bytes(range(64)) + bytes([195, 2, 0]))


def family_seeds() -> None:
    """The MFAC family target (fuzz_family.c): its own generator, so the seeds above stay."""
    rng = random.Random(20261217)
    for i in range(24):
        write("family", f"random-{i:02d}", bytes(rng.randrange(256) for _ in range(rng.randrange(8, 700))))
    # each form with its defaults (form byte, mask 0/1 = law, K 20, structure byte, no vectors),
    # then plausible steps (op even: small y; selector >= 160: small yd) and ends of iteration
    steps = bytes([2, 170, 0, 16]) * 22 + bytes([191, 170, 0, 8, 170, 0, 8])
    for name, form, st in (("pfdl-L3", 0, 2), ("ffdl-1-2", 1, 13), ("mimo-2", 2, 2), ("mimo-4", 2, 4)):
        for law in (0, 1):
            body = steps if form != 2 else (bytes([2, 170, 0, 16, 170, 0, 12]) * 22 + bytes([191] + [170, 0, 8] * st))
            write("family", f"{name}-law{law}", bytes([form, law, 18, st, 16, 100]) + body * 3)
    # invalid form, a parameter of another form, bad vectors
    write("family", "invalid-form", bytes([252, 0, 18, 0, 0]))
    write("family", "other-form-param", bytes([1, 0, 18, 241, 0]))
    write("family", "vectors", bytes([0, 0, 18, 2, 3, 2] + [10] * 8 + [3] + [20] * 8) + steps)

    # UTF-8 (issue 18): a byte-order mark, ill-formed sequences, well-formed multi-byte text
    write("json", "utf8-bom", b'\xef\xbb\xbf{"a": 1}')
    write("json", "utf8-invalid", b'["\xff", "\xc0\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80", "\xe2\x82"]')
    write("json", "utf8-valid", '["caf\u00e9", "\u2603", "\U0001f600"]'.encode())
    lcm_seeds()
    py_seeds()


def py_seeds() -> None:
    """fuzz_py_loaders.py: selector byte (0 scenario, 1 tracking experiment, 2 navigation
    experiment), then the document: the shipped scenarios and experiments."""
    for p in sorted((ROOT / "sil" / "scenarios").glob("*.json")):
        write("py_loaders", f"scenario-{p.stem}", b"\0" + p.read_bytes())
    for p in sorted((ROOT / "sil" / "experiments").glob("*.json")):
        sel = b"\2" if "navigate" in p.stem else b"\1"
        write("py_loaders", f"experiment-{p.stem}", sel + p.read_bytes())
    write("py_loaders", "experiment-deep", b"\1" + b"[" * 5000 + b"]" * 5000)
    write("py_loaders", "navigate-types", b'\2{"laps": 1e999, "K": "x", "set": 5}')
    # the first finding (fixed: navigate.effective checks the types of its objects)
    write("py_loaders", "navigate-tracker-int", b'\2{"tracker": 5}')


def lcm_seeds() -> None:
    """fuzz_lcm: the first byte picks the type (fuzz_lcm.c's order); each type's zero message,
    one byte short, two bytes long, NaN bit patterns, a wrong fingerprint. Needs the build's
    generated Python codecs (build/gen/lcm/python, made by make)."""
    import sys
    gen = ROOT / "build" / "gen" / "lcm" / "python"
    if not (gen / "navctl").is_dir():
        print("make_seeds: no generated LCM types (run make): lcm seeds not written")
        return
    sys.path.insert(0, str(gen))
    import navctl
    names = ["run_control_t", "tracker_command_t", "tracker_state_t", "node_status_t",
             "planner_command_t", "planner_state_t", "planner_result_t", "nav_command_t",
             "nav_state_t", "nav_lap_t", "tracker_command_m_t", "tracker_state_m_t"]
    for i, name in enumerate(names):
        enc = getattr(navctl, name)().encode()
        k = (len(enc) - 8) // 8
        nan = enc[:8] + bytes([0x7f, 0xf8, 0, 0, 0, 0, 0, 1]) * k + enc[8 + 8 * k:]
        for tag, data in (("zero", enc), ("short", enc[:-1]), ("long", enc + b"\0\0"),
                          ("nanbits", nan), ("badfp", bytes(8) + enc[8:])):
            write("lcm", f"{i:02d}-{name}-{tag}", bytes([i]) + data)


if __name__ == "__main__":
    import sys as _sys
    if _sys.argv[1:] == ["can_seg"]:  # only the segmentation seeds
        can_seg_seeds()
    else:
        main()
