# navctl - the one entry point.
#   make          build the firmware core and the host programs (build/host/bin)
#   make test     set up (apt packages, .venv), build, run every test
#   make sil      the main job (see README.md); TRANSPORT=can runs it over CAN FD in a VM
#   make bench    benchmarks that print figures
#   make clean    remove build/
# Set-up runs only what is missing: a second run does no network work.

SHELL := /bin/bash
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
CPPFLAGS_COMMON := -Ifirmware/core -Ifirmware/loop -Ifirmware/ports/linux -Isil/plants \
                   -DNAVCTL_VERSION_STR='"$(VERSION)"'
HOST_CFLAGS := $(CSTD) $(OPT)
LINUX_DEFS := -D_POSIX_C_SOURCE=200809L

# apt packages the build and the tests need (installed only when missing)
APT_PKGS := build-essential libcmocka-dev valgrind python3-venv

# ---------------------------------------------------------------- sources
CORE_SRC := $(wildcard firmware/core/*.c)
LOOP_SRC := $(wildcard firmware/loop/*.c)
PORT_SRC_ALL := $(wildcard firmware/ports/linux/*.c)
PORT_MAINS := $(filter %_main.c,$(PORT_SRC_ALL))
PORT_SRC := $(filter-out %_main.c,$(PORT_SRC_ALL))
PLANT_SRC := $(wildcard sil/plants/*.c)
UNIT_SRC := $(wildcard tests/unit/test_*.c)
BENCH_SRC := $(wildcard tools/bench/bench_*.c)

obj = $(patsubst %.c,$(1)/obj/%.o,$(2))

CORE_OBJ := $(call obj,$(HOST),$(CORE_SRC))
LOOP_OBJ := $(call obj,$(HOST),$(LOOP_SRC))
PORT_OBJ := $(call obj,$(HOST),$(PORT_SRC))
PLANT_OBJ := $(call obj,$(HOST),$(PLANT_SRC))

PROGS := $(patsubst firmware/ports/linux/%_main.c,$(HOST)/bin/navctl-%,$(PORT_MAINS))
UNIT_BINS := $(patsubst tests/unit/%.c,$(BUILD)/test/%,$(UNIT_SRC))
ASAN_BINS := $(patsubst tests/unit/%.c,$(BUILD)/asan/test/%,$(UNIT_SRC))
BENCH_BINS := $(patsubst tools/bench/%.c,$(HOST)/bin/%,$(BENCH_SRC))
EXAMPLE := $(HOST)/bin/example-embed

.PHONY: all setup apt venv test test-unit test-asan test-py check-core sil bench clean help

all: $(PROGS) $(EXAMPLE)

help:
	@sed -n '2,8p' Makefile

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
# One object per source; objects of firmware/core live under */obj/firmware/core/ only.
$(HOST)/obj/firmware/core/%.o: firmware/core/%.c
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) $(CPPFLAGS_COMMON) -MMD -MP -c $< -o $@

$(HOST)/obj/firmware/loop/%.o: firmware/loop/%.c
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) $(CPPFLAGS_COMMON) -MMD -MP -c $< -o $@

$(HOST)/obj/%.o: %.c
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) $(LINUX_DEFS) $(CPPFLAGS_COMMON) -MMD -MP -c $< -o $@

# Each firmware/ports/linux/NAME_main.c is the program navctl-NAME (more rules in mk/*.mk).
$(HOST)/bin/navctl-%: $(HOST)/obj/firmware/ports/linux/%_main.o $(PORT_OBJ) $(PLANT_OBJ) $(CORE_OBJ)
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) $^ -lm -o $@

# The README's "embedding the tracker" example, built and run by make test.
$(EXAMPLE): $(HOST)/obj/firmware/examples/embed_tracker.o $(CORE_OBJ)
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) $^ -lm -o $@

$(HOST)/bin/bench_%: $(HOST)/obj/tools/bench/bench_%.o $(PORT_OBJ) $(PLANT_OBJ) $(CORE_OBJ)
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) $^ -lm -o $@

# ---------------------------------------------------------------- unit tests
$(BUILD)/test/test_%: $(HOST)/obj/tests/unit/test_%.o $(PORT_OBJ) $(PLANT_OBJ) $(LOOP_OBJ) $(CORE_OBJ)
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) $^ -lcmocka -lm -o $@

# Sanitizer build of the same tests (separate tree).
ASAN := $(BUILD)/asan
ASAN_CFLAGS := $(CSTD) -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
$(ASAN)/obj/%.o: %.c
	@mkdir -p $(@D)
	$(CC) $(ASAN_CFLAGS) $(LINUX_DEFS) $(CPPFLAGS_COMMON) -MMD -MP -c $< -o $@

$(ASAN)/test/test_%: $(ASAN)/obj/tests/unit/test_%.o $(call obj,$(ASAN),$(PORT_SRC) $(PLANT_SRC) $(LOOP_SRC) $(CORE_SRC))
	@mkdir -p $(@D)
	$(CC) $(ASAN_CFLAGS) $^ -lcmocka -lm -o $@

VALGRIND := valgrind --quiet --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite,indirect

test-unit: $(UNIT_BINS)
	@set -e; for t in $(UNIT_BINS); do echo "== valgrind $$t"; $(VALGRIND) $$t; done

test-asan: $(ASAN_BINS)
	@set -e; for t in $(ASAN_BINS); do echo "== asan+ubsan $$t"; $$t; done

check-core: $(CORE_OBJ) $(LOOP_OBJ)
	@bash tests/check_core.sh $(CORE_OBJ) $(LOOP_OBJ)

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
	@$(MAKE) --no-print-directory test-fuzz-replay
	@$(MAKE) --no-print-directory test-py

# ---------------------------------------------------------------- main job, benchmarks
TRANSPORT ?= lcm
sil: setup all
	$(PY) -m sil reproduce --transport $(TRANSPORT)

bench: setup all $(BENCH_BINS) cross
	$(PY) tools/bench/run.py --bin $(HOST)/bin

clean:
	rm -rf $(BUILD)

-include $(wildcard mk/*.mk)
-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
