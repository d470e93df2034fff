# mk/pyext.mk - the navctl Python package's C extension (issue 20): setup.py builds
# navctl/_core*.so (double) and navctl/_core_f*.so (float) in place, with the project's flags.
# `make` rebuilds it when a source of setup.py's list (EXT_SOURCES, read from setup.py: the one
# list), a header of its include folders or setup.py changes; objects go to $(BUILD)/pyext.
#   make pyext       only the extension
PYEXT_DIR := $(BUILD)/pyext
PYEXT_STAMP := $(PYEXT_DIR)/.stamp
PYEXT_SRC := $(shell sed -n '/^EXT_SOURCES = \[/,/^\]/p' setup.py | grep -o '"[^"]*\.c"' | tr -d '"')
PYEXT_INC := $(shell sed -n 's/^INCLUDE_DIRS = \[\(.*\)\]/\1/p' setup.py | tr -d '",')
PYEXT_DEPS := setup.py VERSION $(CORE_SRC) $(PYEXT_SRC) \
              $(foreach d,$(PYEXT_INC) navctl,$(wildcard $(d)/*.h))

.PHONY: pyext pyext-clean

$(PYEXT_STAMP): $(PYEXT_DEPS) $(VENV)/.stamp
	@mkdir -p $(@D)
	@echo "  PYEXT   navctl._core navctl._core_f"
	@NAVCTL_WERROR=1 $(PY) -W ignore setup.py -q build_ext --force --inplace --build-temp $(PYEXT_DIR) \
	    >$(PYEXT_DIR)/build.log 2>&1 || { cat $(PYEXT_DIR)/build.log; exit 1; }
	@touch $@

pyext: $(PYEXT_STAMP)

all: $(PYEXT_STAMP)
test-py: $(PYEXT_STAMP)
bench: $(PYEXT_STAMP)

pyext-clean:
	rm -f navctl/_core*.so
clean: pyext-clean
# tests/py compares the float build with the float host programs
test-py: $(BUILD)/float/bin/navctl-track $(BUILD)/float/bin/navctl-plan
