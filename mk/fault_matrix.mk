# mk/fault_matrix.mk - make faults: the fault matrix (issue 12, item 4; tools/faults.py).
# Every fault (plant killed, plant stopped beyond the time-out, 1 % and 20 % answer loss with a
# fixed seed, duplicates, reordering, corrupted payload, wrong fingerprint / CRC, NaN state, bad
# configuration, CAN interface down) over LCM (private network namespaces) and over CAN FD (one
# boot of the CAN VM): exit code, safe command, time to detect, log complete, results
# unchanged. Prints the matrix, writes $(BUILD)/faults/matrix.md (for the README) and
# matrix.json; fails when a row does not hold. About 5 minutes, most of it the emulated VM.
#   make faults                      both transports
#   make faults FAULTS_ARGS='--transport lcm --only loss20,reorder'

FAULTS_ARGS ?=

.PHONY: faults
faults: setup all
	NAVCTL_BIN=$(abspath $(HOST)/bin) $(PY) tools/faults.py --bin $(HOST)/bin --build $(BUILD) \
	    --out $(BUILD)/faults $(FAULTS_ARGS)
