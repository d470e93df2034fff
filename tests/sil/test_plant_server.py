"""The plants' reply bytes and counters, pinned: every plant driven in-process over fake buses
(tests/sil/plant_drive.py) gives the bytes recorded before the plants became one lockstep
server with a codec per transport (issue 16): a change to the server, a codec or the fault
wrapper that changes a byte on the wire fails here."""
import pytest

import plant_drive

EXPECTED = {l.split()[0]: l for l in """
trk_lcm 215 replies 9538 bytes df367001f9fbf885 {"rx": 250, "tx": 215, "duplicates": 27, "stale": 16, "unexpected": 5, "malformed": 14}
trk_lcm_mismatch 2 replies 114 bytes 73a061ffc8438bd9 {"rx": 250, "tx": 2, "duplicates": 0, "stale": 0, "unexpected": 234, "malformed": 14}
trk_can 214 replies 13696 bytes 916cdc86098828e7 {"rx": 253, "tx": 214, "duplicates": 26, "stale": 16, "unexpected": 1, "malformed": 0, "crc_errors": 13, "unknown_id": 10, "status": 9}
trk_can_mismatch 2 replies 128 bytes acafb8180dfad995 {"rx": 253, "tx": 2, "duplicates": 0, "stale": 0, "unexpected": 229, "malformed": 0, "crc_errors": 13, "unknown_id": 10, "status": 9}
rob_lcm 49 replies 286015 bytes b0b88a40ae5368d9 {"rx": 55, "tx": 49, "duplicates": 5, "stale": 3, "unexpected": 0, "malformed": 3, "moves": 39, "collisions": 0, "over_capacity": 0}
rob_lcm3 49 replies 286015 bytes 5e75c055ffedb911 {"rx": 55, "tx": 49, "duplicates": 5, "stale": 3, "unexpected": 0, "malformed": 3, "moves": 39, "collisions": 10, "over_capacity": 0}
rob_can 162 replies 10368 bytes 1485522e02c17e2a {"rx": 57, "tx": 162, "duplicates": 5, "stale": 3, "unexpected": 0, "malformed": 0, "crc_errors": 3, "unknown_id": 2, "info": 2, "moves": 39, "collisions": 0, "over_capacity": 0}
rob_can3 107 replies 6848 bytes 4894c861b57c9946 {"rx": 57, "tx": 107, "duplicates": 5, "stale": 3, "unexpected": 0, "malformed": 0, "crc_errors": 3, "unknown_id": 2, "info": 2, "moves": 39, "collisions": 10, "over_capacity": 0}
mec_lcm 137 replies 148996 bytes 75d928d4cf4b18da {"rx": 155, "tx": 137, "duplicates": 17, "stale": 10, "unexpected": 0, "malformed": 8, "queries": 19, "steps": 81, "laps": 3, "collisions": 0, "safe_commands": 9}
trk_lcm_faults 162 replies 7206 bytes c0b722e1752497a1 {"rx": 250, "tx": 215, "duplicates": 27, "stale": 16, "unexpected": 5, "malformed": 14}
trk_can_faults 267 replies 17088 bytes d9e107f3a95dea28 {"rx": 253, "tx": 214, "duplicates": 26, "stale": 16, "unexpected": 1, "malformed": 0, "crc_errors": 13, "unknown_id": 10, "status": 9}
""".strip().splitlines()}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_plant_replies_unchanged(name, capsys):
    assert plant_drive.run(name) == EXPECTED[name]
