"""The CAN runner's host path: on a kernel with vcan the runs go in a private namespace on the
host (vcan0 created there, never in the main namespace); elsewhere (these machines) in the VM."""
import subprocess

import pytest

from sil.transport import can_batch
from sil.transport.vm import VmError


def test_native_command_sets_up_vcan_inside_a_private_namespace():
    argv = can_batch.native_command("true", "vcan0")
    assert argv[:3] == ["unshare", "--net", "sh"]
    script = argv[-1]
    for part in ("ip link set lo up", "type vcan", "mtu 72", "txqueuelen 1000", "ip link set up vcan0"):
        assert part in script
    assert script.endswith("&& true")


def test_host_path_used_when_the_kernel_has_vcan_else_refused(tmp_path):
    if can_batch.host_has_vcan():
        p = subprocess.run(can_batch.native_command("ip -details link show vcan0", "vcan0"),
                           capture_output=True, text=True, timeout=30)
        assert p.returncode == 0 and "vcan" in p.stdout
    else:
        with pytest.raises(VmError, match="no vcan"):
            can_batch.run_jobs([], tmp_path, tmp_path / "work", use_vm=False)
