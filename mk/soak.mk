# Soak (issue 18): one long lockstep run over LCM (SOAK_STEPS, default 10^6 steps) with the
# node's memory, counters and round-trip latency percentiles sampled over time (tools/soak.py);
# the figures in $(BUILD)/soak/soak.json. make test runs a 2000-step slice (tests/sil/test_soak.py).
#   make soak [SOAK_STEPS=1000000] [SOAK_PLANT=c|python]
SOAK_STEPS ?= 1000000
SOAK_PLANT ?= c
.PHONY: soak
soak: setup all
	NAVCTL_BIN=$(abspath $(HOST)/bin) $(PY) -m tools.soak --steps $(SOAK_STEPS) \
	  --plant-impl $(SOAK_PLANT) --out $(BUILD)/soak
