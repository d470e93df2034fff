"""Judging a fault-matrix row from its logs (tools/faults.py; shared with the SIL fault tests)."""
from sil.logs.readers import decoded
from sil.transport import lcm_bus


def assert_log_complete(run_dir, bindir, K, unanswered_tail=0):
    """The node's log holds every message up to the fault: its requests carry consecutive
    sequence numbers; every request except the last `unanswered_tail` has its answer (same seq)
    logged after it; each iteration's commands run k = 1, 2, ... without a gap; and every
    message in the plant's log (as far as the plant wrote it) is in the node's log, byte for
    byte. Returns (requests, answered seqs)."""
    events = decoded(run_dir / "node.lcmlog", bindir)
    reqs, answered, pos = [], set(), {}
    for i, (ch, msg, _) in enumerate(events):
        seq = msg.seq & 0xFFFFFFFF
        if ch in (lcm_bus.CH_RUN_NODE, lcm_bus.CH_TRACK_CMD):
            if seq not in pos:
                pos[seq] = i
                reqs.append((ch, msg))
        elif ch in (lcm_bus.CH_RUN_PLANT, lcm_bus.CH_TRACK_STATE):
            if seq in pos and pos[seq] < i:
                answered.add(seq)
    assert reqs, "no request in the node's log"
    seqs = [m.seq & 0xFFFFFFFF for _, m in reqs]
    for a, b in zip(seqs, seqs[1:]):
        assert b == (a + 1) & 0xFFFFFFFF, f"request seqs not consecutive: {a} then {b}"
    need = seqs[:len(seqs) - unanswered_tail] if unanswered_tail else seqs
    missing = [s for s in need if s not in answered]
    assert not missing, f"requests without their answer in the node's log: {missing[:10]}"
    ks = {}
    for ch, msg in reqs:
        if ch == lcm_bus.CH_TRACK_CMD and msg.status == 0:
            ks.setdefault(msg.iteration, []).append(msg.k)
    for n, kk in ks.items():
        assert kk == list(range(1, len(kk) + 1)), f"iteration {n}: commands k not 1..{len(kk)}"
        assert len(kk) <= K
    plant_log = run_dir / "plant.lcmlog"
    if plant_log.is_file() and plant_log.stat().st_size > 0:
        node_payloads = {(ch, d) for ch, _, d in events}
        node_end = max(ts for _, _, _, ts in decoded(run_dir / "node.lcmlog", bindir, True))
        # what the plant logged while the node ran (not answers to re-sends it found queued
        # after a SIGCONT, when the node had already gone)
        plant_events = [(ch, d) for ch, _, d, ts in decoded(plant_log, bindir, True) if ts <= node_end]
        lost = [e for e in plant_events if e not in node_payloads]
        assert not lost, f"{len(lost)} messages of the plant's log are not in the node's log"
    return reqs, answered
