# Fuzzing (issue 12): libFuzzer targets in tests/fuzz/fuzz_*.c (tracker capacity 64 steps here,
# so that the per-operation state snapshots of the invariant checks stay cheap).
#   make fuzz [FUZZ_SECONDS=60]   run each target for FUZZ_SECONDS with ASan+UBSan (clang)
#   make test-fuzz-replay         replay the seed corpus (gcc, ASan+UBSan; part of make test)
FUZZ_SECONDS ?= 60
FUZZ_DIR := $(BUILD)/fuzz
FUZZ_NAMES := $(patsubst tests/fuzz/fuzz_%.c,%,$(wildcard tests/fuzz/fuzz_*.c))
FUZZ_LIB_SRC = $(CORE_SRC) $(LOOP_SRC) $(PORT_SRC) firmware/frames/can_frames.c $(CAN_GEN_C) $(SIM_SRC)
CLANG ?= clang-14
FUZZ_CFLAGS := -std=c11 -Wall -Wextra -Werror -ffp-contract=off -O1 -g -fno-omit-frame-pointer \
               -fsanitize=address,undefined -fno-sanitize-recover=all -DMFAC_K_CAPACITY=64u
FUZZ_APT := clang-14 libclang-rt-14-dev libfuzzer-14-dev

# libFuzzer tree (clang) and replay tree (gcc, ASan+UBSan), both from the template
$(eval $(call TREE_RULES,$(FUZZ_DIR)/lf,$(CLANG),$(FUZZ_CFLAGS) -fsanitize=fuzzer-no-link,$(LINUX_DEFS),,$(CAN_GEN_C)))
$(eval $(call TREE_RULES,$(FUZZ_DIR)/replay,$(CC),$(ASAN_CFLAGS) -DMFAC_K_CAPACITY=64u,$(LINUX_DEFS),,$(CAN_GEN_C)))

$(FUZZ_DIR)/lf/fuzz_%: $(FUZZ_DIR)/lf/obj/tests/fuzz/fuzz_%.o $(call obj,$(FUZZ_DIR)/lf,$(FUZZ_LIB_SRC))
	$(LINK)
	$(Q)$(CLANG) $(FUZZ_CFLAGS) -fsanitize=fuzzer $^ -lm -o $@

$(FUZZ_DIR)/replay/fuzz_%: $(FUZZ_DIR)/replay/obj/tests/fuzz/fuzz_%.o $(FUZZ_DIR)/replay/obj/tests/fuzz/replay.o \
                           $(call obj,$(FUZZ_DIR)/replay,$(FUZZ_LIB_SRC))
	$(LINK)
	$(Q)$(CC) $(ASAN_CFLAGS) $^ -lm -o $@

.PHONY: fuzz test-fuzz-replay fuzz-apt
fuzz-apt:
	@bash tools/setup_apt.sh $(FUZZ_APT)

test-fuzz-replay: $(patsubst %,$(FUZZ_DIR)/replay/fuzz_%,$(FUZZ_NAMES))
	@set -e; for t in $(FUZZ_NAMES); do printf '== replay %-10s ' $$t; \
	  $(FUZZ_DIR)/replay/fuzz_$$t tests/fuzz/corpus/$$t; done

# Each target runs on a working copy of its seed corpus (new inputs stay under build/);
# findings (crash-*, leak-*, timeout-*) are written to $(FUZZ_DIR)/findings/<target>/.
fuzz: fuzz-apt
	@$(MAKE) --no-print-directory $(patsubst %,$(FUZZ_DIR)/lf/fuzz_%,$(FUZZ_NAMES))
	@set -e; for t in $(FUZZ_NAMES); do \
	  mkdir -p $(FUZZ_DIR)/work/$$t $(FUZZ_DIR)/findings/$$t; \
	  cp -n tests/fuzz/corpus/$$t/* $(FUZZ_DIR)/work/$$t/ 2>/dev/null || true; \
	  echo "== fuzz $$t for $(FUZZ_SECONDS) s"; \
	  $(FUZZ_DIR)/lf/fuzz_$$t -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 -max_len=4096 \
	    -artifact_prefix=$(FUZZ_DIR)/findings/$$t/ $(FUZZ_DIR)/work/$$t tests/fuzz/corpus/$$t \
	    2>$(FUZZ_DIR)/$$t.log || { tail -40 $(FUZZ_DIR)/$$t.log; exit 1; }; \
	  grep -E 'stat::number_of_executed_units|stat::new_units_added|cov:' $(FUZZ_DIR)/$$t.log | tail -3; \
	done
