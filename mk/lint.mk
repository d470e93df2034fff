# Static analysis (issue 12): make lint = cppcheck (all project C; MISRA C:2012 addon on
# firmware/core with the deviations of tools/lint/misra-deviations.txt) and clang-tidy with the
# checked-in .clang-tidy. Zero findings, or a documented suppression (NOLINT with a reason,
# or a deviation line). Generated code (build/gen) is not linted.
LINT_APT := cppcheck clang-tidy
APT_PKGS += $(LINT_APT)
LINT_SRC := $(CORE_SRC) $(LOOP_SRC) $(PORT_SRC) $(PORT_MAINS) $(PLANT_SRC) \
            $(wildcard firmware/examples/*.c tools/bench/bench_*.c)
LINT_LCM_SRC = $(NODE_SRC) $(LCM_PLANT_SRC) $(wildcard tools/bench/lcm/*.c)
LINT_DIR := $(BUILD)/lint
LINT_INC := -Ifirmware/core -Ifirmware/loop -Ifirmware/ports/linux -Isil/plants
CPPCHECK := cppcheck --std=c11 --error-exitcode=1 --inline-suppr --quiet -D__GNUC__ \
            --suppress=missingIncludeSystem --suppress=unusedStructMember --suppress=unmatchedSuppression
TIDY_FLAGS := -std=c11 $(LINUX_DEFS) -DNAVCTL_VERSION_STR='"lint"' $(LINT_INC)

.PHONY: lint lint-cppcheck lint-misra lint-tidy
lint: lint-cppcheck lint-misra lint-tidy
	@echo "lint: no findings"

lint-cppcheck:
	@mkdir -p $(LINT_DIR)/cppcheck
	$(CPPCHECK) --enable=warning,performance,portability --cppcheck-build-dir=$(LINT_DIR)/cppcheck \
	    $(LINT_INC) $(LINUX_DEFS) $(LINT_SRC)

lint-misra:
	@mkdir -p $(LINT_DIR)/misra
	@grep -v '^#' tools/lint/misra-deviations.txt | grep . > $(LINT_DIR)/misra-suppressions.txt
	$(CPPCHECK) --addon=misra --cppcheck-build-dir=$(LINT_DIR)/misra \
	    --suppressions-list=$(LINT_DIR)/misra-suppressions.txt -Ifirmware/core $(CORE_SRC) $(LOOP_SRC)

lint-tidy: $(if $(LCM_STAMP),$(LCM_STAMP))
	@set -e; for f in $(LINT_SRC); do \
	  clang-tidy --quiet $$f -- $(TIDY_FLAGS) 2>&1 | grep -vE '^[0-9]+ warnings? (and [0-9]+ errors? )?generated' ; \
	  test $${PIPESTATUS[0]} -eq 0 || { echo "clang-tidy: findings in $$f"; exit 1; }; done
	@set -e; for f in $(LINT_LCM_SRC); do \
	  clang-tidy --quiet $$f -- $(TIDY_FLAGS) $(LCM_CPPFLAGS) 2>&1 | grep -vE '^[0-9]+ warnings? (and [0-9]+ errors? )?generated' ; \
	  test $${PIPESTATUS[0]} -eq 0 || { echo "clang-tidy: findings in $$f"; exit 1; }; done
