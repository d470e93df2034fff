# mk/cross.mk - cross-compilation for MCU targets and the qemu self-tests (issue 10).
#   make cross        toolchains (installed when missing), then per target: the core and the loop,
#                     the self-test image and the benchmark image (.elf under $(BUILD)/cross/)
#   make test-cross   builds and runs every self-test image under qemu (exit status = verdict)
#   make size         flash/RAM of the core and the loop per target at the default capacities
#   make bench-cross  the size / stack / instruction table (tools/bench/cross.py)
# Targets: m0 (Cortex-M0, microbit), m3 (mps2-an385), m4f (float build, mps2-an386),
# m7 (double FPU, mps2-an500), rv32imac and rv32imafc (float build; qemu riscv32 virt).
# Each is built with the toolchain libm ("libm") and, once navctl.h selects firmware/core/nmath
# with -DNAVCTL_PORTABLE_MATH, with the portable math option ("nmath", bit-identical to the host). Expected values come from
# host builds of navctl-track and navctl-plan with the same real type and math option.

XB := $(BUILD)/cross
XPORT := firmware/ports/baremetal
XTEST := tests/target
X_PKGS := gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm gcc-riscv64-unknown-elf \
          picolibc-riscv64-unknown-elf qemu-system-misc
X_TARGETS := m0 m3 m4f m7 rv32imac rv32imafc
X_MATHS := libm $(if $(shell grep -ls NAVCTL_PORTABLE_MATH firmware/core/navctl.h),nmath)
X_TIMEOUT ?= 300
X_JOBS ?= $(shell nproc 2>/dev/null || echo 2)
X_ITER := 85
X_SCEN := concave 3D-1
X_METHODS := conv_vt exp_vt
X_OPT := -Os -g -ffunction-sections -fdata-sections
PYTHON_X ?= python3

# ---------------------------------------------------------------- targets
X_ARM_CC := arm-none-eabi-gcc
X_RV_CC := riscv64-unknown-elf-gcc
X_QEMU_OPTS := -nographic -monitor none -serial none -semihosting-config enable=on,target=native

X_m0_CC := $(X_ARM_CC)
X_m0_CFLAGS := -mcpu=cortex-m0 -mthumb -mfloat-abi=soft
X_m0_LDFLAGS := $(X_m0_CFLAGS) --specs=nano.specs
X_m0_BOARD := microbit
X_m0_ARCH := cortex-m
X_m0_REAL := double
# 16 KB of RAM: a smaller tracker (K <= 300), VT list, CAN queue and source buffer.
X_m0_CAP := -DMFAC_K_CAPACITY=300u -DPM_VT_CAPACITY=32u -DCAN_LOOPBACK_DEPTH=4u -DTT_SOURCE_BUF=24u
X_m0_BENCHCAP := -DMFAC_K_CAPACITY=200u -DPM_VT_CAPACITY=32u -DCAN_LOOPBACK_DEPTH=4u
X_m0_K := 300
X_m0_QEMU := qemu-system-arm -M microbit

X_m3_CC := $(X_ARM_CC)
X_m3_CFLAGS := -mcpu=cortex-m3 -mthumb -mfloat-abi=soft
X_m3_LDFLAGS := $(X_m3_CFLAGS) --specs=nano.specs
X_m3_BOARD := mps2-an385
X_m3_ARCH := cortex-m
X_m3_REAL := double
X_m3_QEMU := qemu-system-arm -M mps2-an385

X_m4f_CC := $(X_ARM_CC)
X_m4f_CFLAGS := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
X_m4f_LDFLAGS := $(X_m4f_CFLAGS) --specs=nano.specs
X_m4f_BOARD := mps2-an386
X_m4f_ARCH := cortex-m
X_m4f_REAL := float
X_m4f_QEMU := qemu-system-arm -M mps2-an386
# the M4F image is a tracker + planner image: the navigation task is compiled out, so that the
# core and loop hold the 16 KB flash budget (tools/bench/cross.py, checked by make test)
X_m4f_TASKS := track plan

X_m7_CC := $(X_ARM_CC)
X_m7_CFLAGS := -mcpu=cortex-m7 -mthumb -mfloat-abi=hard -mfpu=fpv5-d16
X_m7_LDFLAGS := $(X_m7_CFLAGS) --specs=nano.specs
X_m7_BOARD := mps2-an500
X_m7_ARCH := cortex-m
X_m7_REAL := double
X_m7_QEMU := qemu-system-arm -M mps2-an500

# RISC-V: csr instructions need _zicsr to compile; the multilib is chosen without it at link.
X_rv32imac_CC := $(X_RV_CC)
X_rv32imac_CFLAGS := -march=rv32imac_zicsr -mabi=ilp32 -mcmodel=medany --specs=picolibc.specs
X_rv32imac_LDFLAGS := -march=rv32imac -mabi=ilp32 -mcmodel=medany --specs=picolibc.specs
X_rv32imac_BOARD := riscv32-virt
X_rv32imac_ARCH := riscv32
X_rv32imac_REAL := double
X_rv32imac_QEMU := qemu-system-riscv32 -M virt -bios none

X_rv32imafc_CC := $(X_RV_CC)
X_rv32imafc_CFLAGS := -march=rv32imafc_zicsr -mabi=ilp32f -mcmodel=medany --specs=picolibc.specs
X_rv32imafc_LDFLAGS := -march=rv32imafc -mabi=ilp32f -mcmodel=medany --specs=picolibc.specs
X_rv32imafc_BOARD := riscv32-virt
X_rv32imafc_ARCH := riscv32
X_rv32imafc_REAL := float
X_rv32imafc_QEMU := qemu-system-riscv32 -M virt -bios none

X_REALDEF_double :=
X_REALDEF_float := -DNAVCTL_REAL_FLOAT
X_MATHDEF_libm :=
X_MATHDEF_nmath := -DNAVCTL_PORTABLE_MATH
# the plant twin and the reference also use the portable functions with that option
X_PLANTDEF_libm :=
X_PLANTDEF_nmath := $(if $(wildcard $(XTEST)/plant_math.h),-include $(XTEST)/plant_math.h)

# ---------------------------------------------------------------- sources
# the Makefile's library lists (the same sources as every other tree)
X_CORE_SRC := $(CORE_SRC)
X_LOOP_SRC := $(LOOP_SRC)
# the bare-metal port and the frame layer (firmware/frames) with the codec cantools generates
# (mk/can.mk), shared with the SocketCAN port
X_PORT_SRC = $(BM_SRC) $(FRAMES_DIR)/can_frames.c $(FRAMES_DIR)/can_seg.c $(CAN_GEN_C)
# the self-test's and the benchmark's plant twin and world (sil/; seen by their sources only)
X_PLANT_SRC := sil/plants/tracking_plant.c sil/plants/mimo2_plant.c sil/sim/geometry.c
X_SELF_SRC := $(XTEST)/selftest.c $(XTEST)/check.c $(XTEST)/plant_peer.c $(XTEST)/world.c $(XTEST)/family.c
X_BENCH_SRC := $(XTEST)/bench.c $(XTEST)/stack.c
X_SIZE_SRC := $(XTEST)/sizes.c
# The tasks an image holds (X_<target>_TASKS, default all three): the tracking task and the
# session always; without nav, the navigation task (its loop module and the core's path
# resampler, which serves only it) is compiled out of the image and of its size figure.
X_TASKS_DEFAULT := track plan nav
X_TASK_nav_SRC := firmware/loop/node_nav.c firmware/loop/node_nav_family.c firmware/core/resample.c
x_tasks = $(or $(X_$(1)_TASKS),$(X_TASKS_DEFAULT))
x_fw = $(filter-out $(if $(filter nav,$(call x_tasks,$(1))),,$(X_TASK_nav_SRC)),$(2))
X_SCEN_C := $(foreach s,$(X_SCEN),$(XB)/gen/scen_$(subst -,_,$(s)).c)

# ---------------------------------------------------------------- set-up
.PHONY: cross test-cross test-budgets size bench-cross cross-tools cross-clean

cross-tools:
	@bash tools/setup_apt.sh $(X_PKGS)

# ---------------------------------------------------------------- host references
# $(XB)/host-<real>-<math>/bin/navctl-{track,plan}: the host build of the same precision/math.
X_HOST_TRACK_SRC := sil/sim/track_main.c firmware/ports/linux/cli.c sil/plants/tracking_experiment.c
X_HOST_PLAN_SRC := sil/sim/plan_main.c $(SIM_SRC) $(PORT_SRC)

define X_HOST_RULES
$(call TREE_RULES,$(XB)/host-$(1)-$(2),$(CC),$(CSTD) -O2 -g $(X_REALDEF_$(1)) $(X_MATHDEF_$(2)),$(LINUX_DEFS),$(X_PLANTDEF_$(2)),$(CAN_GEN_C))

$(XB)/host-$(1)-$(2)/bin/navctl-track: $$(call obj,$(XB)/host-$(1)-$(2),$$(X_HOST_TRACK_SRC) $$(X_PLANT_SRC) $$(X_CORE_SRC))
	$$(LINK)
	$$(Q)$$(CC) $$^ -lm -o $$@

$(XB)/host-$(1)-$(2)/bin/navctl-plan: $$(call obj,$(XB)/host-$(1)-$(2),$$(X_HOST_PLAN_SRC) $$(X_CORE_SRC))
	$$(LINK)
	$$(Q)$$(CC) $$^ -lm -o $$@
endef
$(foreach r,double float,$(foreach m,libm nmath,$(eval $(call X_HOST_RULES,$(r),$(m)))))

# Reference outputs: $(XB)/ref/<real>-<math>-K<K>/...
define X_REF_RULES
$(XB)/ref/$(1)-$(2)-K$(3)/track-%.csv: $(XB)/host-$(1)-$(2)/bin/navctl-track
	@mkdir -p $$(@D)
	$$(Q)$$< --law $$* --K $(3) --iterations $(X_ITER) --quiet --csv $$@ >/dev/null

$(XB)/ref/$(1)-$(2)-K$(3)/plan-concave-%.json: $(XB)/host-$(1)-$(2)/bin/navctl-plan sil/scenarios/concave.json
	@mkdir -p $$(@D)
	$$(Q)$$< sil/scenarios/concave.json --method $$* --json $$@ >/dev/null

$(XB)/ref/$(1)-$(2)-K$(3)/plan-3D-1-%.json: $(XB)/host-$(1)-$(2)/bin/navctl-plan sil/scenarios/3D-1.json
	@mkdir -p $$(@D)
	$$(Q)$$< sil/scenarios/3D-1.json --method $$* --json $$@ >/dev/null
endef
$(foreach r,double float,$(foreach m,libm nmath,$(foreach k,300 500,$(eval $(call X_REF_RULES,$(r),$(m),$(k))))))

# Scenario data as C, from the JSON files.
$(XB)/gen/scen_%.c: $(XTEST)/gen_scenario.py
	@mkdir -p $(@D)
	$(say) GEN $@
	$(Q)$(PYTHON_X) $(XTEST)/gen_scenario.py sil/scenarios/$(subst _,-,$*).json $@
$(XB)/gen/scen_concave.c: sil/scenarios/concave.json
$(XB)/gen/scen_3D_1.c: sil/scenarios/3D-1.json

# ---------------------------------------------------------------- per target and math option
# $(1) target, $(2) math option, $(3) real type, $(4) K of the experiment, $(5) a variant's
# folder suffix and $(6) its extra flags (empty for the images of every target)
define X_TARGET_RULES
X_D_$(1)_$(2)$(5) := $(XB)/$(1)/$(2)$(5)
X_CF_$(1)_$(2)$(5) := $$(CSTD) $(X_OPT) $$(X_$(1)_CFLAGS) $$(X_REALDEF_$(3)) $$(X_MATHDEF_$(2)) \
                  $$(X_$(1)_CAP) $(6) -DTT_TARGET='"$(1)"' -I$(XB)/$(1)/$(2)$(5)/gen -I$(XPORT)/boards/$$(X_$(1)_ARCH)
X_REF_$(1)_$(2)$(5) := $(XB)/ref/$(3)-$(2)-K$(4)

$(call TREE_RULES,$(XB)/$(1)/$(2)$(5),$$(X_$(1)_CC),$$(X_CF_$(1)_$(2)$(5)),,$$(X_PLANTDEF_$(2)),$(CAN_GEN_C))

$(XB)/$(1)/$(2)$(5)/gen/expected.c: $(XTEST)/gen_expected.py \
    $$(foreach l,conventional exponential,$$(X_REF_$(1)_$(2)$(5))/track-$$(l).csv) \
    $$(foreach s,$(X_SCEN),$$(foreach m,$(X_METHODS),$$(X_REF_$(1)_$(2)$(5))/plan-$$(s)-$$(m).json))
	@mkdir -p $$(@D)
	$$(say) GEN $$@
	$(Q)$(PYTHON_X) $(XTEST)/gen_expected.py --out $$@ --host "host $(3) $(2) build (navctl-track --K $(4), navctl-plan)" \
	    --K $(4) --iterations $(X_ITER) \
	    $$(foreach l,conventional exponential,--track $$(l)=$$(X_REF_$(1)_$(2)$(5))/track-$$(l).csv) \
	    $$(foreach s,$(X_SCEN),$$(foreach m,$(X_METHODS),--plan $$(s):$$(m)=$$(X_REF_$(1)_$(2)$(5))/plan-$$(s)-$$(m).json))

$(XB)/$(1)/$(2)$(5)/obj/gen/%.o: $(XB)/$(1)/$(2)$(5)/gen/%.c
	@mkdir -p $$(@D)
	$$(Q)$$(X_$(1)_CC) $$(X_CF_$(1)_$(2)$(5)) $$(INC_sil) -MMD -MP -c $$< -o $$@

$(XB)/$(1)/$(2)$(5)/obj/gen/scen_%.o: $(XB)/gen/scen_%.c
	@mkdir -p $$(@D)
	$$(Q)$$(X_$(1)_CC) $$(X_CF_$(1)_$(2)$(5)) $$(INC_sil) -MMD -MP -c $$< -o $$@

X_COMMON_OBJ_$(1)_$(2)$(5) := $$(call obj,$(XB)/$(1)/$(2)$(5),$$(call x_fw,$(1),$$(X_CORE_SRC) $$(X_LOOP_SRC)) $$(X_PORT_SRC) \
    $$(wildcard $(XPORT)/boards/$$(X_$(1)_ARCH)/*.c) $(XPORT)/boards/$$(X_$(1)_BOARD)/board.c $$(X_PLANT_SRC))

$(XB)/$(1)/$(2)$(5)/selftest.elf: $$(X_COMMON_OBJ_$(1)_$(2)$(5)) $$(call obj,$(XB)/$(1)/$(2)$(5),$$(X_SELF_SRC)) \
    $(XB)/$(1)/$(2)$(5)/obj/gen/expected.o $$(foreach s,$(X_SCEN),$(XB)/$(1)/$(2)$(5)/obj/gen/scen_$$(subst -,_,$$(s)).o) \
    $(XPORT)/boards/$$(X_$(1)_BOARD)/link.ld
	$$(LINK)
	$$(Q)$$(X_$(1)_CC) $$(X_$(1)_LDFLAGS) -nostartfiles -L$(XPORT)/boards/$$(X_$(1)_ARCH) \
	    -T$(XPORT)/boards/$$(X_$(1)_BOARD)/link.ld -Wl,--gc-sections -Wl,-Map=$$@.map \
	    $$(filter %.o,$$^) -lm -o $$@

$(XB)/$(1)/$(2)$(5)/selftest.pass: $(XB)/$(1)/$(2)$(5)/selftest.elf $(XTEST)/qemu_run.sh
	@bash $(XTEST)/qemu_run.sh $(X_TIMEOUT) $(XB)/$(1)/$(2)$(5)/selftest.log $$(X_$(1)_QEMU) $(X_QEMU_OPTS) -kernel $$<
	@touch $$@
endef
$(foreach t,$(X_TARGETS),$(foreach m,$(X_MATHS),$(eval $(call X_TARGET_RULES,$(t),$(m),$(X_$(t)_REAL),$(or $(X_$(t)_K),500)))))
# The classic-CAN profile's self-test (issue 17): the M4F image with the tracker over classic
# CAN parts of at most 8 bytes (tests/target/selftest.c, NAVCTL_SELFTEST_CAN_CLASSIC), against
# the same expected values; in $(XB)/m4f/<math>-classic, run by test-cross with the others.
X_CLASSIC_TARGETS := m4f
$(foreach t,$(X_CLASSIC_TARGETS),$(foreach m,$(X_MATHS),$(eval $(call X_TARGET_RULES,$(t),$(m),$(X_$(t)_REAL),$(or $(X_$(t)_K),500),-classic,-DNAVCTL_SELFTEST_CAN_CLASSIC))))

# ---------------------------------------------------------------- benchmark and size builds
# $(XB)/<target>/bench/: the benchmark image (bench.c) with the portable math when present;
# $(XB)/<target>/size/: core and loop at the default capacities (also -fstack-usage and
# -fcallgraph-info for the static stack figure).
X_BMATH := $(lastword $(X_MATHS))
# the size figure counts nmath.o only when the portable math is selected
X_SIZE_CORE_SRC := $(if $(filter nmath,$(X_BMATH)),$(X_CORE_SRC),$(filter-out firmware/core/nmath.c,$(X_CORE_SRC)))
define X_BENCH_RULES
X_BCF_$(1) := $$(CSTD) $(X_OPT) $$(X_$(1)_CFLAGS) $$(X_REALDEF_$$(X_$(1)_REAL)) $$(X_MATHDEF_$(X_BMATH)) \
              $$(X_$(1)_BENCHCAP) -DTT_TARGET='"$(1)"' -I$(XPORT)/boards/$$(X_$(1)_ARCH)

$(call TREE_RULES,$(XB)/$(1)/bench,$$(X_$(1)_CC),$$(X_BCF_$(1)),,$$(X_PLANTDEF_$(X_BMATH)),$(CAN_GEN_C))

$(XB)/$(1)/bench/bench.elf: $$(call obj,$(XB)/$(1)/bench,$$(call x_fw,$(1),$$(X_CORE_SRC) $$(X_LOOP_SRC)) $$(X_PORT_SRC) \
    $$(wildcard $(XPORT)/boards/$$(X_$(1)_ARCH)/*.c) $(XPORT)/boards/$$(X_$(1)_BOARD)/board.c \
    $$(X_PLANT_SRC) $$(X_BENCH_SRC)) $(XPORT)/boards/$$(X_$(1)_BOARD)/link.ld
	$$(LINK)
	$$(Q)$$(X_$(1)_CC) $$(X_$(1)_LDFLAGS) -nostartfiles -L$(XPORT)/boards/$$(X_$(1)_ARCH) \
	    -T$(XPORT)/boards/$$(X_$(1)_BOARD)/link.ld -Wl,--gc-sections -Wl,-Map=$$@.map \
	    $$(filter %.o,$$^) -lm -o $$@

$(call TREE_RULES,$(XB)/$(1)/size,$$(X_$(1)_CC),$$(CSTD) $(X_OPT) $$(X_$(1)_CFLAGS) $$(X_REALDEF_$$(X_$(1)_REAL)) $$(X_MATHDEF_$(X_BMATH)) -fstack-usage -fcallgraph-info=su,,,$(CAN_GEN_C))

X_SIZE_FW_OBJ_$(1) := $$(call obj,$(XB)/$(1)/size,$$(call x_fw,$(1),$$(X_SIZE_CORE_SRC) $$(X_LOOP_SRC)))
X_SIZE_OBJ_$(1) := $$(X_SIZE_FW_OBJ_$(1)) $$(call obj,$(XB)/$(1)/size,$$(X_SIZE_SRC))
endef
$(foreach t,$(X_TARGETS),$(eval $(call X_BENCH_RULES,$(t))))

X_SELFTESTS := $(foreach t,$(X_TARGETS),$(foreach m,$(X_MATHS),$(XB)/$(t)/$(m)/selftest.elf)) \
               $(foreach t,$(X_CLASSIC_TARGETS),$(foreach m,$(X_MATHS),$(XB)/$(t)/$(m)-classic/selftest.elf))
X_BENCHES := $(foreach t,$(X_TARGETS),$(XB)/$(t)/bench/bench.elf)
X_SIZE_OBJS := $(foreach t,$(X_TARGETS),$(X_SIZE_OBJ_$(t)))

# The table reads this file to know the targets, boards, qemu commands and the objects of each
# image's size figure. Written on every run (the source lists come from wildcards: a file added
# or removed changes it), replaced only when its content changed.
.PHONY: FORCE
$(XB)/targets.json: FORCE
	@mkdir -p $(@D)
	@printf '{\n' > $@.tmp
	@$(foreach t,$(X_TARGETS),printf '  "%s": {"board": "%s", "real": "%s", "cc": "%s", "ldflags": "%s", "qemu": "%s", "maths": "%s", "bench_math": "%s", "tasks": "%s", "size_objs": "%s"},\n' \
	    $(t) $(X_$(t)_BOARD) $(X_$(t)_REAL) $(X_$(t)_CC) "$(X_$(t)_LDFLAGS)" "$(X_$(t)_QEMU) $(X_QEMU_OPTS)" "$(strip $(X_MATHS))" "$(X_BMATH)" \
	    "$(strip $(call x_tasks,$(t)))" "$(strip $(X_SIZE_FW_OBJ_$(t)))" >> $@.tmp;)
	@printf '  "_": {}\n}\n' >> $@.tmp
	@if cmp -s $@.tmp $@; then rm -f $@.tmp; else mv $@.tmp $@; fi

cross: cross-tools
	@$(MAKE) --no-print-directory -j$(X_JOBS) $(X_SELFTESTS) $(X_BENCHES) $(X_SIZE_OBJS) $(XB)/targets.json

test-cross: cross
	@bash $(XTEST)/run_all.sh $(X_TIMEOUT) $(foreach t,$(X_TARGETS),$(foreach m,$(X_MATHS),"$(t)/$(m)|$(XB)/$(t)/$(m)|$(X_$(t)_QEMU) $(X_QEMU_OPTS)")) \
	    $(foreach t,$(X_CLASSIC_TARGETS),$(foreach m,$(X_MATHS),"$(t)/$(m)-classic|$(XB)/$(t)/$(m)-classic|$(X_$(t)_QEMU) $(X_QEMU_OPTS)"))

size: cross
	@$(PYTHON_X) tools/bench/cross.py --cross $(XB) --size-only

bench-cross: cross
	@$(PYTHON_X) tools/bench/cross.py --cross $(XB)

# make test: the flash and stack budgets (and the M4F tracker-step budget) hold; the table is
# printed and any figure over its budget fails. First the checker is shown to fail on a
# budget that cannot hold (1 B of flash, 1 B of stack).
test-budgets: cross
	@if $(PYTHON_X) tools/bench/cross.py --cross $(XB) --strict --flash-budget 1 --stack-budget 1 >/dev/null; then \
	  echo "test-budgets: the budget check passed an impossible budget" >&2; exit 1; fi
	@$(PYTHON_X) tools/bench/cross.py --cross $(XB) --strict

cross-clean:
	rm -rf $(XB)
