# Static analysis (issue 12): make lint = cppcheck (all project C; MISRA C:2012 addon on
# firmware/core and firmware/loop with the deviations of tools/lint/misra-deviations.txt) and
# clang-tidy with the checked-in .clang-tidy. Zero findings, or a documented suppression (NOLINT
# with a reason, or a deviation line). Generated code ($(BUILD)/gen) and third-party headers
# (LCM) are not linted.
#   make lint           the three below, in parallel (LINT_JOBS, default: all cores)
#   make lint-cppcheck  cppcheck --enable=warning,performance,portability, per source group
#   make lint-misra     cppcheck --addon=misra on the core and the loop
#   make lint-tidy      clang-tidy, one stamp a source ($(LINT_DIR)/tidy/...ok): a warm run
#                       re-checks only the sources changed since (or all, when a header, the
#                       configuration or this file changed)
# Source groups and their flags (the build's, see mk/node.mk, mk/can.mk, mk/cross.mk):
#   host      core, loop, Linux port and programs, plants (and the world plants' core), example,
#             bench drivers
#   lcm       node port, LCM plant, LCM ping-pong: + LCM and generated headers (+ CAN: the node
#             speaks both)
#   can       SocketCAN port, frame layer, the C plants over CAN: + generated CAN codec header
#   bm        bare-metal port, target tests: freestanding (+ the CAN frame layer and codec)
#   arm, rv   board code: freestanding, clang-tidy for the real target (inline asm), the
#             toolchain's libc headers
LINT_APT := cppcheck clang-tidy
APT_PKGS += $(LINT_APT)
LINT_DIR = $(BUILD)/lint
LINT_JOBS ?= $(shell nproc 2>/dev/null || echo 2)

LINT_XPORT := firmware/ports/baremetal
LINT_XTEST := tests/target
LINT_ARM_BOARDS := microbit mps2-an385 mps2-an386 mps2-an500
LINT_SRC_host = $(CORE_SRC) $(LOOP_SRC) $(PORT_SRC) $(SIM_MAINS) $(SIM_SRC) $(PLANT_SRC) \
                $(wildcard firmware/examples/*.c tools/bench/*.c sil/plants/lockstep/*.c)
# (spelled out: mk/node.mk is read after this file, and prerequisites are expanded when read)
LINT_SRC_lcm = $(wildcard firmware/ports/linux/node/*.c sil/plants/lcm/*.c tools/bench/lcm/*.c)
LINT_SRC_can = $(wildcard firmware/ports/linux/can/*.c firmware/frames/*.c sil/plants/can/world_can.c \
                 sil/plants/can/robot_plant_can.c sil/plants/can/mecanum_plant_can.c)
LINT_SRC_bm = $(wildcard $(LINT_XPORT)/*.c $(LINT_XTEST)/*.c)
LINT_SRC_arm = $(wildcard $(LINT_XPORT)/boards/cortex-m/*.c $(foreach b,$(LINT_ARM_BOARDS),$(LINT_XPORT)/boards/$(b)/*.c))
LINT_SRC_rv = $(wildcard $(LINT_XPORT)/boards/riscv32/*.c $(LINT_XPORT)/boards/riscv32-virt/*.c)
LINT_ALL_SRC = $(LINT_SRC_host) $(LINT_SRC_lcm) $(LINT_SRC_can) $(LINT_SRC_bm) $(LINT_SRC_arm) $(LINT_SRC_rv)
LINT_MISRA_SRC = $(CORE_SRC) $(LOOP_SRC)

LINT_INC := -Ifirmware/core -Ifirmware/loop -Ifirmware/ports/linux -Isil/plants -Isil/sim
LINT_XINC := -Ifirmware/core -Ifirmware/loop -I$(LINT_XPORT) -Isil/plants -Isil/sim -Ifirmware/ports/linux -I$(LINT_XTEST)
LINT_GEN_CAN = -Ifirmware/ports/linux/can -Ifirmware/frames -I$(BUILD)/gen/can
LINT_DEFS := -DNAVCTL_VERSION_STR='"lint"' -DTT_TARGET='"lint"'
# Flags of each group, for both tools (cppcheck takes -I/-D only; LCM's own headers are
# third-party: -isystem for clang-tidy, left out of cppcheck's include path).
LINT_F_host = $(LINUX_DEFS) $(LINT_INC) -Imsgs/navctl
LINT_F_lcm = $(LINUX_DEFS) $(LINT_INC) -isystem $(LCM_GEN_C) -Imsgs/navctl -Ifirmware/ports/linux/node $(LINT_GEN_CAN)
LINT_F_can = $(LINUX_DEFS) $(LINT_INC) $(LINT_GEN_CAN)
LINT_F_bm = $(LINT_XINC) $(LINT_GEN_CAN)
LINT_F_arm = $(LINT_XINC) $(LINT_GEN_CAN) -I$(LINT_XPORT)/boards/cortex-m
LINT_F_rv = $(LINT_XINC) $(LINT_GEN_CAN) -I$(LINT_XPORT)/boards/riscv32
# clang-tidy only: target and libc of the freestanding groups (the bm group is target-neutral C)
LINT_TIDY_lcm = -isystem $(LCM_SP)/include
LINT_TIDY_bm = -ffreestanding
LINT_TIDY_arm = --target=arm-none-eabi -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
                -ffreestanding -isystem /usr/lib/arm-none-eabi/include
LINT_TIDY_rv = --target=riscv32-unknown-elf -march=rv32imafc -mabi=ilp32f -ffreestanding \
               -isystem /usr/lib/picolibc/riscv64-unknown-elf/include
# cppcheck only: it reads no system header, so it gets the target macros it needs. nmath.c
# refuses excess-precision builds by FLT_EVAL_METHOD (float.h; 0 on every supported target).
LINT_CPPC_arm = -D__arm__ -D__ARM_FP=4
LINT_CPPC_rv = -D__riscv -D__riscv_flen=32

CPPCHECK := cppcheck --std=c11 --error-exitcode=1 --inline-suppr --quiet -D__GNUC__ -DFLT_EVAL_METHOD=0 \
            --suppress=missingIncludeSystem --suppress=unusedStructMember --suppress=unmatchedSuppression
LINT_GROUPS := host lcm can bm arm rv
LINT_GEN_DEPS = $(BUILD)/gen/lcm/.stamp $(BUILD)/gen/can/navctl_can.h

.PHONY: lint lint-cppcheck lint-misra lint-tidy $(addprefix lint-cppcheck-,$(LINT_GROUPS))
lint:
	@$(MAKE) --no-print-directory -k -j$(LINT_JOBS) -Otarget lint-cppcheck lint-misra lint-tidy
	@echo "lint: no findings"

lint-cppcheck: $(addprefix lint-cppcheck-,$(LINT_GROUPS))

# one cppcheck run per group (whole-group analysis), cached in $(LINT_DIR)/cppcheck-<group>
$(addprefix lint-cppcheck-,$(LINT_GROUPS)): lint-cppcheck-%: $(LINT_GEN_DEPS)
	@mkdir -p $(LINT_DIR)/cppcheck-$*
	$(CPPCHECK) --enable=warning,performance,portability --cppcheck-build-dir=$(LINT_DIR)/cppcheck-$* \
	    $(LINT_DEFS) $(LINT_F_$*) $(LINT_CPPC_$*) $(LINT_SRC_$*)

lint-misra:
	@mkdir -p $(LINT_DIR)/misra
	@grep -v '^#' tools/lint/misra-deviations.txt | grep . > $(LINT_DIR)/misra-suppressions.txt
	$(CPPCHECK) --addon=misra --cppcheck-build-dir=$(LINT_DIR)/misra \
	    --suppressions-list=$(LINT_DIR)/misra-suppressions.txt -Ifirmware/core -Ifirmware/loop $(LINT_MISRA_SRC)

# clang-tidy: a stamp per source; the group of a source gives its flags
LINT_TIDY_OK = $(foreach g,$(LINT_GROUPS),$(patsubst %.c,$(LINT_DIR)/tidy/$(g)/%.ok,$(LINT_SRC_$(g))))
LINT_HDRS = $(shell find firmware sil tools tests msgs -name '*.h' 2>/dev/null)
LINT_TIDY_FLAGS = -std=c11 $(LINT_DEFS)

lint-tidy: $(LINT_TIDY_OK)

define LINT_TIDY_RULE
$(LINT_DIR)/tidy/$(1)/%.ok: %.c .clang-tidy mk/lint.mk $$(LINT_HDRS) | $$(LINT_GEN_DEPS)
	@mkdir -p $$(@D)
	@clang-tidy --quiet $$< -- $$(LINT_TIDY_FLAGS) $$(LINT_TIDY_$(1)) $$(LINT_F_$(1)) 2>&1 \
	  | { grep -vE '^[0-9]+ warnings? (and [0-9]+ errors? )?generated' || true; }; \
	  test $$$${PIPESTATUS[0]} -eq 0 || { echo "clang-tidy: findings in $$<"; exit 1; }
	@touch $$@
endef
$(foreach g,$(LINT_GROUPS),$(eval $(call LINT_TIDY_RULE,$(g))))
