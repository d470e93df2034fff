# mk/variants.mk - the real-type and math-library variants of the core (issue 9).
#   make test-variants   builds and runs, in each variant, the tracker and nmath unit tests
#                        (not under valgrind), checks the variant core objects, runs the
#                        nmath sample sweep (1e5 inputs per function and precision against
#                        long double libm) and the portable-vs-libm experiment comparison
#   make variants        only builds them
# Variants (separate trees; the default double + libm build is $(HOST) and $(BUILD)/test):
#   $(BUILD)/float        -DNAVCTL_REAL_FLOAT                         float + libm
#   $(BUILD)/pmath        -DNAVCTL_PORTABLE_MATH                      double + nmath
#   $(BUILD)/float-pmath  -DNAVCTL_REAL_FLOAT -DNAVCTL_PORTABLE_MATH  float + nmath
# Each tree holds obj/ (obj/firmware/core/ has only firmware/core objects), test/ (test_mfac,
# test_nmath, test_mfac_family) and bin/ (navctl-track, navctl-plan, nmath_step: the tracker-step driver that
# make bench counts with callgrind).

NM_VARIANTS := float pmath float-pmath
NM_VDEFS_float := -DNAVCTL_REAL_FLOAT
NM_VDEFS_pmath := -DNAVCTL_PORTABLE_MATH
NM_VDEFS_float-pmath := -DNAVCTL_REAL_FLOAT -DNAVCTL_PORTABLE_MATH
NM_SWEEP_N ?= 100000

.PHONY: variants test-variants check-core-variants

# $(1) = variant name
define NM_VARIANT_RULES
$(call TREE_RULES,$(BUILD)/$(1),$(CC),$(HOST_CFLAGS) $(NM_VDEFS_$(1)),$(LINUX_DEFS),,$(CAN_GEN_C))

NM_CORE_OBJ_$(1) := $$(call obj,$(BUILD)/$(1),$$(CORE_SRC))
NM_PLANT_OBJ_$(1) := $$(call obj,$(BUILD)/$(1),$$(PLANT_SRC))
NM_PORT_OBJ_$(1) := $$(call obj,$(BUILD)/$(1),$$(PORT_SRC) $$(SIM_SRC))

$(BUILD)/$(1)/test/test_mfac: $(BUILD)/$(1)/obj/tests/unit/test_mfac.o $$(NM_PLANT_OBJ_$(1)) $$(NM_CORE_OBJ_$(1))
	$$(LINK)
	$$(Q)$$(CC) $$(HOST_CFLAGS) $$^ -lcmocka -lm -o $$@

$(BUILD)/$(1)/test/test_mfac_family: $(BUILD)/$(1)/obj/tests/unit/test_mfac_family.o $$(NM_PLANT_OBJ_$(1)) $$(NM_CORE_OBJ_$(1))
	@mkdir -p $$(@D)
	$$(CC) $$(HOST_CFLAGS) $$^ -lcmocka -lm -o $$@

$(BUILD)/$(1)/test/test_nmath: $(BUILD)/$(1)/obj/tests/unit/test_nmath.o $$(NM_CORE_OBJ_$(1))
	$$(LINK)
	$$(Q)$$(CC) $$(HOST_CFLAGS) $$^ -lcmocka -lm -o $$@

$(BUILD)/$(1)/bin/navctl-%: $(BUILD)/$(1)/obj/sil/sim/%_main.o $$(NM_PORT_OBJ_$(1)) $$(NM_PLANT_OBJ_$(1)) $$(NM_CORE_OBJ_$(1))
	$$(LINK)
	$$(Q)$$(CC) $$(HOST_CFLAGS) $$^ -lm -o $$@

$(BUILD)/$(1)/bin/nmath_step: $(BUILD)/$(1)/obj/tools/bench/nmath_step.o $$(NM_PLANT_OBJ_$(1)) $$(NM_CORE_OBJ_$(1))
	$$(LINK)
	$$(Q)$$(CC) $$(HOST_CFLAGS) $$^ -lm -o $$@

NM_BINS_$(1) := $(BUILD)/$(1)/test/test_mfac $(BUILD)/$(1)/test/test_nmath $(BUILD)/$(1)/test/test_mfac_family \
                $(BUILD)/$(1)/bin/navctl-track $(BUILD)/$(1)/bin/navctl-plan $(BUILD)/$(1)/bin/nmath_step
endef
$(foreach v,$(NM_VARIANTS),$(eval $(call NM_VARIANT_RULES,$(v))))

# the default variant's step driver (double + libm), beside the host programs
$(HOST)/bin/nmath_step: $(HOST)/obj/tools/bench/nmath_step.o $(PLANT_OBJ) $(CORE_OBJ)
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ -lm -o $@

NM_ALL_BINS := $(foreach v,$(NM_VARIANTS),$(NM_BINS_$(v))) $(HOST)/bin/nmath_step \
               $(HOST)/bin/bench_nmath $(HOST)/bin/navctl-track $(HOST)/bin/navctl-plan \
               $(BUILD)/test/test_mfac $(BUILD)/test/test_nmath $(BUILD)/test/test_mfac_family

variants: $(NM_ALL_BINS)

check-core-variants: $(foreach v,$(NM_VARIANTS),$(NM_CORE_OBJ_$(v)))
	@set -e; for v in $(NM_VARIANTS); do \
	  bash tests/check_core.sh $(BUILD)/$$v/obj/firmware/core/*.o | sed "s/^/[$$v] /"; done

test-variants: variants venv
	@$(MAKE) --no-print-directory check-core-variants
	@set -e; for t in $(BUILD)/test/test_mfac $(BUILD)/test/test_nmath $(BUILD)/test/test_mfac_family \
	    $(foreach v,$(NM_VARIANTS),$(BUILD)/$(v)/test/test_mfac $(BUILD)/$(v)/test/test_nmath $(BUILD)/$(v)/test/test_mfac_family); do \
	  echo "== $$t"; $$t; done
	@echo "== nmath sample sweep: $(NM_SWEEP_N) inputs per function and precision"
	@$(HOST)/bin/bench_nmath --sweep $(NM_SWEEP_N)
	@echo "== portable math vs libm: tracker experiment and planner scenarios"
	NAVCTL_BUILD=$(abspath $(BUILD)) $(PY) -m pytest -q -p no:cacheprovider tests/variants/check_variants.py

# make bench runs tools/bench/nmath.py (module tools.bench.nmath): it needs the variants' step
# drivers and bench_nmath
bench: $(NM_ALL_BINS)
