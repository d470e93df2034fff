# Coverage (issue 12): make coverage builds the unit tests and host programs with --coverage
# in build/cov, runs the unit tests and the pytest suite against those programs, and prints
# gcovr's line and branch summary for the core modules (HTML report in build/cov/html/).
COV := $(BUILD)/cov
COV_CFLAGS := $(CSTD) -O0 -g --coverage

$(eval $(call TREE_RULES,$(COV),$(CC),$(COV_CFLAGS),$(LINUX_DEFS),,$(CAN_GEN_C)))

$(COV)/test/test_%: $(COV)/obj/tests/unit/test_%.o
	$(LINK)
	$(Q)$(CC) $(COV_CFLAGS) $^ -lcmocka -lm -o $@
$(foreach t,$(UNIT_NAMES),$(eval $(COV)/test/$(t): $(call obj,$(COV),$(call unit_srcs,$(t)))))

$(COV)/bin/navctl-%: $(COV)/obj/sil/sim/%_main.o $(call obj,$(COV),$(PORT_SRC) $(SIM_SRC) $(PLANT_SRC) $(CORE_SRC))
	$(LINK)
	$(Q)$(CC) $(COV_CFLAGS) $^ -lm -o $@

COV_UNIT := $(patsubst tests/unit/%.c,$(COV)/test/%,$(UNIT_SRC))
COV_PROGS := $(patsubst sil/sim/%_main.c,$(COV)/bin/navctl-%,$(SIM_MAINS))

.PHONY: coverage
coverage: setup
	@find $(COV) -name '*.gcda' -delete 2>/dev/null || true
	@$(MAKE) --no-print-directory $(COV_UNIT) $(COV_PROGS) $(HOST)/bin/example-embed
	@set -e; for t in $(COV_UNIT); do $$t >/dev/null; done
	@cp -f $(HOST)/bin/example-embed $(COV)/bin/ 2>/dev/null || true
	NAVCTL_BIN=$(abspath $(COV)/bin) $(PY) -m pytest -q -p no:cacheprovider tests/sil/test_track_cli.py \
	    $(wildcard tests/sil/test_plan_cli.py) || true
	@mkdir -p $(COV)/html
	$(VENV)/bin/gcovr --root . --object-directory $(COV) --filter firmware/core/ --txt-metric branch \
	    --html-details $(COV)/html/index.html --print-summary --exclude-unreachable-branches \
	    --exclude-throw-branches | tail -20
