# Soak (issue 18): one long lockstep run over LCM (SOAK_STEPS, default 10^6 steps) with the
# node's memory, counters and round-trip latency percentiles sampled over time (tools/soak.py);
# the figures in $(BUILD)/soak/soak.json. make test runs a 2000-step slice (tests/sil/test_soak.py).
#   make soak [SOAK_STEPS=1000000] [SOAK_PLANT=c|python] [SOAK_PERIOD_US=1000] [SOAK_TRANSPORT=can]
# SOAK_PERIOD_US: real-time mode (the node acts every N us; 10^6 steps at 1000 us take ~17 min),
# the node's real-time report (periods, late, overruns, jitter) in soak.json; 0: lockstep.
SOAK_STEPS ?= 1000000
SOAK_PLANT ?= c
SOAK_PERIOD_US ?= 0
# SOAK_TRANSPORT=can: CAN FD on vcan (this host's kernel, else the whole soak inside the CAN VM,
# where the runner takes the host path); make test runs a 2000-step slice of it in the VM
# (tests/sil/test_can_host_path.py)
SOAK_TRANSPORT ?= lcm
.PHONY: soak
soak: setup all $(if $(filter can,$(SOAK_TRANSPORT)),can-vm)
	NAVCTL_BIN=$(abspath $(HOST)/bin) $(PY) -m tools.soak --steps $(SOAK_STEPS) \
	  --plant-impl $(SOAK_PLANT) --period-us $(SOAK_PERIOD_US) --transport $(SOAK_TRANSPORT) \
	  --out $(BUILD)/soak$(if $(filter can,$(SOAK_TRANSPORT)),-can)
