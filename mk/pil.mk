# mk/pil.mk - processor in the loop (issue 22): the node's image on its emulated core, talking
# to the host's plant over the board's UART (SLCAN lines of the frame layer's CAN FD frames).
#   make pil          the PIL images $(BUILD)/cross/<target>/pil/pil.elf and $(BUILD)/cross/pil.json
#   make test-pil     a short PIL tracking run and planner run per target against the Python
#                     plants, compared bit for bit with the host build of the same real type
#                     and math (tests/sil/test_pil.py); part of make test
# Targets: m4f (mps2-an386, float), m7 (mps2-an500, double), rv32imafc (riscv32 virt, float).
# The images are built with the portable math option (the same bits as the host) and the
# default capacities; the tracker + plan self-test images and the flash budget are unchanged.
# Uses mk/cross.mk's per-target variables (X_<t>_CC, _CFLAGS, _LDFLAGS, _BOARD, _ARCH, _QEMU).

PIL_TARGETS := m4f m7 rv32imafc
PIL_MATH := $(lastword $(X_MATHS))
PIL_UART_m4f := -DPIL_UART_CMSDK -I$(XPORT)/boards/cmsdk-uart
PIL_UART_m7 := -DPIL_UART_CMSDK -I$(XPORT)/boards/cmsdk-uart
PIL_UART_rv32imafc := -DPIL_UART_NS16550 -I$(XPORT)/boards/riscv32-virt
PIL_UART_SRC_m4f := $(XPORT)/boards/cmsdk-uart/uart_cmsdk.c
PIL_UART_SRC_m7 := $(XPORT)/boards/cmsdk-uart/uart_cmsdk.c
PIL_UART_SRC_rv32imafc := $(XPORT)/boards/riscv32-virt/uart_ns16550.c
# the PIL runs in icount mode: one instruction = one virtual nanosecond (the step counts)
# the planner task's frames (multi-frame states and results) and its bare-metal transport
PIL_PLAN_SRC := $(FRAMES_DIR)/can_plan_frames.c $(XPORT)/pil/pil_plan.c
PIL_QEMU_OPTS := -nographic -monitor none -semihosting-config enable=on,target=native -icount shift=0

.PHONY: pil test-pil

define PIL_RULES
PIL_CF_$(1) := $$(CSTD) $(X_OPT) $$(X_$(1)_CFLAGS) $$(X_REALDEF_$$(X_$(1)_REAL)) $$(X_MATHDEF_$(PIL_MATH)) \
               -DTT_TARGET='"$(1)"' -I$(XPORT)/boards/$$(X_$(1)_ARCH) -I$(XPORT)/pil $$(PIL_UART_$(1))

$(call TREE_RULES,$(XB)/$(1)/pil,$$(X_$(1)_CC),$$(PIL_CF_$(1)),,,$(CAN_GEN_C))

PIL_OBJ_$(1) := $$(call obj,$(XB)/$(1)/pil,$$(call x_fw,$(1),$$(X_CORE_SRC) $$(X_LOOP_SRC)) $$(X_PORT_SRC) \
    $$(wildcard $(XPORT)/boards/$$(X_$(1)_ARCH)/*.c) $(XPORT)/boards/$$(X_$(1)_BOARD)/board.c \
    $$(PIL_UART_SRC_$(1)) $(PIL_PLAN_SRC) $(XPORT)/pil/pil_main.c)

$(XB)/$(1)/pil/pil.elf: $$(PIL_OBJ_$(1)) $(XPORT)/boards/$$(X_$(1)_BOARD)/link.ld
	$$(LINK)
	$$(Q)$$(X_$(1)_CC) $$(X_$(1)_LDFLAGS) -nostartfiles -L$(XPORT)/boards/$$(X_$(1)_ARCH) \
	    -T$(XPORT)/boards/$$(X_$(1)_BOARD)/link.ld -Wl,--gc-sections -Wl,-Map=$$@.map \
	    $$(filter %.o,$$^) -lm -o $$@
endef
$(foreach t,$(PIL_TARGETS),$(eval $(call PIL_RULES,$(t))))

# what the bridge needs per target: the image, the qemu command, the real type, the clock
$(XB)/pil.json: mk/pil.mk mk/cross.mk
	@mkdir -p $(@D)
	@printf '{\n' > $@.tmp
	@$(foreach t,$(PIL_TARGETS),printf '  "%s": {"elf": "%s", "board": "%s", "real": "%s", "math": "%s", "qemu": "%s"},\n' \
	    $(t) $(abspath $(XB)/$(t)/pil/pil.elf) $(X_$(t)_BOARD) $(X_$(t)_REAL) $(PIL_MATH) "$(X_$(t)_QEMU) $(PIL_QEMU_OPTS)" >> $@.tmp;)
	@printf '  "_": {}\n}\n' >> $@.tmp
	@mv $@.tmp $@

pil: cross-tools
	@$(MAKE) --no-print-directory -j$(X_JOBS) $(foreach t,$(PIL_TARGETS),$(XB)/$(t)/pil/pil.elf) $(XB)/pil.json

# the SLCAN codec's unit test (tests/unit/test_slcan.c: valgrind, ASan and coverage trees)
PIL_CODEC_SRC := $(XPORT)/slcan.c
$(BUILD)/test/test_slcan: $(call obj,$(HOST),$(PIL_CODEC_SRC))
$(ASAN)/test/test_slcan: $(call obj,$(ASAN),$(PIL_CODEC_SRC))
$(COV)/test/test_slcan: $(call obj,$(COV),$(PIL_CODEC_SRC))

# the float host node (navctl-node of the float-pmath tree): the float images' planner reference,
# the same real type and math as the image against the same Python robot plant (over LCM); the
# float navctl-plan is no reference there: its world (sensing, clearances) is in float too
PIL_FNODE := $(BUILD)/float-pmath/bin/navctl-node
$(PIL_FNODE): $(call obj,$(BUILD)/float-pmath,$(NODE_SRC) $(PORT_SRC) $(LCM_GEN_SRC) $(LOOP_SRC) \
              $(CORE_SRC) $(CANPORT_SRC) $(FRAMES_SRC))
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ $(LCM_LIBS) -lm -o $@
$(call obj,$(BUILD)/float-pmath,$(NODE_SRC) $(LCM_GEN_SRC)): | $(LCM_STAMP)

# make test: tests/sil/test_pil.py needs the images and the host references of the same real
# type with the portable math (navctl-track of the pmath and float-pmath variants, navctl-plan of
# pmath, navctl-node of float-pmath: see PIL_FNODE)
PIL_REFS := $(BUILD)/pmath/bin/navctl-track $(BUILD)/float-pmath/bin/navctl-track \
            $(BUILD)/pmath/bin/navctl-plan $(BUILD)/float-pmath/bin/navctl-node
test-py: pil $(PIL_REFS)

test-pil: pil $(PIL_REFS) venv
	$(PY) -m pytest -q tests/sil/test_pil.py

# make sil TARGET=m4f: the reproduction processor in the loop on that target, its tracking rows
# and its planner rows (sil/transports.py: transport pil-<target>)
ifeq ($(origin TARGET),command line)
TRANSPORT := pil-$(TARGET)
sil: pil
endif

# make bench: the worst control step per target against a 1 kHz deadline (tools/bench/pil.py)
bench: bench-pil
.PHONY: bench-pil
bench-pil: pil venv
	$(PY) -m tools.bench.pil --cross $(XB) --bin $(HOST)/bin

# make lint: the PIL main, its planner transport and the CMSDK UART driver with the arm group
# (mk/lint.mk)
PIL_LINT_ARM := $(XPORT)/boards/cmsdk-uart/uart_cmsdk.c $(XPORT)/pil/pil_main.c $(XPORT)/pil/pil_plan.c
LINT_SRC_arm += $(PIL_LINT_ARM)
LINT_F_arm += -I$(XPORT)/boards/cmsdk-uart -I$(XPORT)/pil -DPIL_UART_CMSDK
lint-tidy: $(patsubst %.c,$(LINT_DIR)/tidy/arm/%.ok,$(PIL_LINT_ARM))
