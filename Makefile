# navctl - the one entry point.
#   make          build the firmware core and the host programs (build/host/bin)
#   make test     set up (apt packages, .venv), build, run every test
#   make sil      the main job (see README.md); TRANSPORT=can runs it over CAN FD in a VM
#   make bench    benchmarks that print figures
#   make clean    remove build/
# Set-up runs only what is missing: a second run does no network work. The build prints one
# line per program or image; V=1 prints every command.

SHELL := /bin/bash
# no built-in rules: every object has its rule here (and make does not try to "remake" the
# dependency files through them)
MAKEFLAGS += --no-builtin-rules
.SUFFIXES:
.DEFAULT_GOAL := all
.DELETE_ON_ERROR:
.SECONDARY:

VERSION := $(shell cat VERSION)
CC ?= cc
BUILD := build
HOST := $(BUILD)/host
VENV := .venv
PY := $(VENV)/bin/python
PYTHON3 ?= python3

WARN := -Wall -Wextra -Werror -pedantic
CSTD := -std=c11 $(WARN) -ffp-contract=off
OPT ?= -O2 -g
HOST_CFLAGS := $(CSTD) $(OPT)
LINUX_DEFS := -D_POSIX_C_SOURCE=200809L
VERSION_DEF := -DNAVCTL_VERSION_STR='"$(VERSION)"'

# the build template (TREE_RULES, obj, lib_flags) and the quiet output (V=1: every command)
include mk/tree.mk

# apt packages the build and the tests need (installed only when missing)
APT_PKGS := build-essential libcmocka-dev valgrind python3-venv

# ---------------------------------------------------------------- sources
# One list per library; every build tree (host, ASan, coverage, the real-type variants, each
# cross target, fuzz) builds these lists with mk/tree.mk's template.
CORE_SRC := $(wildcard firmware/core/*.c)
LOOP_SRC := $(wildcard firmware/loop/*.c)
# the frame layer: CAN frame packing, multi-frame assembly, CRC, over the generated codec
# (CAN_GEN_C, mk/can.mk)
FRAMES_SRC = $(wildcard firmware/frames/*.c) $(CAN_GEN_C)
# the Linux port's host-side helpers: options, JSON, the scenario loader
PORT_SRC := $(wildcard firmware/ports/linux/*.c)
# the SocketCAN port, the node (mk/can.mk, mk/node.mk), the bare-metal port (mk/cross.mk)
CANPORT_SRC := $(wildcard firmware/ports/linux/can/*.c)
NODE_SRC := $(wildcard firmware/ports/linux/node/*.c)
BM_SRC := $(wildcard firmware/ports/baremetal/*.c)
# the in-process simulators (sil/sim/NAME_main.c = navctl-NAME) and their world geometry
SIM_MAINS := $(wildcard sil/sim/*_main.c)
SIM_SRC := $(filter-out %_main.c,$(wildcard sil/sim/*.c))
# the C twin of the tracking plant (the simulators' and the tests' plant)
PLANT_SRC := $(wildcard sil/plants/*.c)
# the C twins of the world plants (the robot and the mecanum plants, mk/node.mk and mk/can.mk):
# the lockstep core, the physics and the options (sil/plants/lockstep), the world geometry
# and the scenario loader
WORLD_PLANT_SRC := $(wildcard sil/plants/lockstep/*.c) sil/sim/geometry.c $(PORT_SRC)
UNIT_SRC := $(wildcard tests/unit/test_*.c)
BENCH_SRC := $(wildcard tools/bench/bench_*.c)

CORE_OBJ := $(call obj,$(HOST),$(CORE_SRC))
LOOP_OBJ := $(call obj,$(HOST),$(LOOP_SRC))
PORT_OBJ := $(call obj,$(HOST),$(PORT_SRC))
SIM_OBJ := $(call obj,$(HOST),$(SIM_SRC))
PLANT_OBJ := $(call obj,$(HOST),$(PLANT_SRC))
WORLD_PLANT_OBJ := $(call obj,$(HOST),$(WORLD_PLANT_SRC)) $(CORE_OBJ)

# What each unit test links besides its own object: a test of the core links the core (and
# the plant twin it runs the tracker against); a test of the loop the loop, the core, the
# scenario loader and the simulators' world; a test of the port the port and the world.
UNIT_LOOP_TESTS := test_node test_node_plan test_node_nav
UNIT_PORT_TESTS := test_scenario test_geometry
unit_srcs = $(if $(filter $(1),$(UNIT_LOOP_TESTS)),$(PORT_SRC) $(SIM_SRC) $(PLANT_SRC) $(LOOP_SRC) $(CORE_SRC),$\
            $(if $(filter $(1),$(UNIT_PORT_TESTS)),$(PORT_SRC) $(SIM_SRC) $(CORE_SRC),$(PLANT_SRC) $(CORE_SRC)))
UNIT_NAMES := $(patsubst tests/unit/%.c,%,$(UNIT_SRC))

PROGS := $(patsubst sil/sim/%_main.c,$(HOST)/bin/navctl-%,$(SIM_MAINS))
UNIT_BINS := $(patsubst tests/unit/%.c,$(BUILD)/test/%,$(UNIT_SRC))
ASAN_BINS := $(patsubst tests/unit/%.c,$(BUILD)/asan/test/%,$(UNIT_SRC))
BENCH_BINS := $(patsubst tools/bench/%.c,$(HOST)/bin/%,$(BENCH_SRC))
EXAMPLE := $(HOST)/bin/example-embed

.PHONY: all setup apt venv test test-unit test-asan test-py check-core sil bench clean help

all: $(PROGS) $(EXAMPLE)

help:
	@sed -n '2,9p' Makefile

# ---------------------------------------------------------------- set-up
apt:
	@bash tools/setup_apt.sh $(APT_PKGS)

# The pinned requirements, then this project itself in editable mode (pyproject.toml), so that
# `python -m sil ...` and `import sil` work from any directory with the venv active.
$(VENV)/.stamp: requirements.txt pyproject.toml setup.py
	@command -v $(PYTHON3) >/dev/null || bash tools/setup_apt.sh python3 python3-venv
	$(PYTHON3) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet -r requirements.txt
	NAVCTL_NO_EXT=1 $(VENV)/bin/pip install --quiet --no-deps -e .
	@touch $@

venv: $(VENV)/.stamp

setup: apt venv

# ---------------------------------------------------------------- host build
# One object per source (objects of firmware/core live under */obj/firmware/core/ only): the
# rules of the host and ASan trees are made at the end of this file (after mk/*.mk, which name
# the generated codecs that come first).

# Each sil/sim/NAME_main.c is the program navctl-NAME (more rules in mk/*.mk).
$(HOST)/bin/navctl-%: $(HOST)/obj/sil/sim/%_main.o $(PORT_OBJ) $(SIM_OBJ) $(PLANT_OBJ) $(CORE_OBJ)
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ -lm -o $@

# The README's "embedding the tracker" example, built and run by make test.
$(EXAMPLE): $(HOST)/obj/firmware/examples/embed_tracker.o $(CORE_OBJ)
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ -lm -o $@

$(HOST)/bin/bench_%: $(HOST)/obj/tools/bench/bench_%.o $(PORT_OBJ) $(SIM_OBJ) $(PLANT_OBJ) $(CORE_OBJ)
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ -lm -o $@

# ---------------------------------------------------------------- unit tests
$(BUILD)/test/test_%: $(HOST)/obj/tests/unit/test_%.o
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ -lcmocka -lm -o $@
$(foreach t,$(UNIT_NAMES),$(eval $(BUILD)/test/$(t): $(call obj,$(HOST),$(call unit_srcs,$(t)))))

# Sanitizer build of the same tests (separate tree).
ASAN := $(BUILD)/asan
ASAN_CFLAGS := $(CSTD) -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer

$(ASAN)/test/test_%: $(ASAN)/obj/tests/unit/test_%.o
	$(LINK)
	$(Q)$(CC) $(ASAN_CFLAGS) $^ -lcmocka -lm -o $@
$(foreach t,$(UNIT_NAMES),$(eval $(ASAN)/test/$(t): $(call obj,$(ASAN),$(call unit_srcs,$(t)))))

VALGRIND := valgrind --quiet --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite,indirect

test-unit: $(UNIT_BINS)
	@set -e; for t in $(UNIT_BINS); do echo "== valgrind $$t"; $(VALGRIND) $$t; done

test-asan: $(ASAN_BINS)
	@set -e; for t in $(ASAN_BINS); do echo "== asan+ubsan $$t"; $$t; done

# the core and loop objects (no heap, no globals), the include direction of firmware/, and a
# self-test showing that the include checks refuse each kind of back-arrow
check-core: $(CORE_OBJ) $(LOOP_OBJ)
	@bash tests/check_core.sh $(CORE_OBJ) $(LOOP_OBJ)
	@bash tests/check_core_selftest.sh

test-py: all venv
	NAVCTL_BIN=$(abspath $(HOST)/bin) $(PY) -m pytest -q tests

test: setup
	@$(MAKE) --no-print-directory all $(UNIT_BINS) $(ASAN_BINS)
	@$(MAKE) --no-print-directory check-core
	@$(MAKE) --no-print-directory -k lint
	@$(MAKE) --no-print-directory test-unit
	@$(MAKE) --no-print-directory test-asan
	@$(MAKE) --no-print-directory test-variants
	@$(MAKE) --no-print-directory test-cross
	@$(MAKE) --no-print-directory test-budgets
	@$(MAKE) --no-print-directory test-fuzz-replay
	@$(MAKE) --no-print-directory test-py

# ---------------------------------------------------------------- main job, benchmarks
TRANSPORT ?= lcm
sil: setup all
	$(PY) -m sil reproduce --transport $(TRANSPORT)

bench: setup all $(BENCH_BINS) cross
	$(PY) -m tools.bench.run --bin $(HOST)/bin

clean:
	rm -rf $(BUILD)

-include $(filter-out mk/tree.mk,$(wildcard mk/*.mk))

# the host and ASan trees (the generated codecs' headers first)
$(eval $(call TREE_RULES,$(HOST),$(CC),$(HOST_CFLAGS),$(LINUX_DEFS),,$(CAN_GEN_C) $(LCM_STAMP)))
$(eval $(call TREE_RULES,$(ASAN),$(CC),$(ASAN_CFLAGS),$(LINUX_DEFS),,$(CAN_GEN_C)))

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
