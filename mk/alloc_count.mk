# mk/alloc_count.mk - the LD_PRELOAD allocation counter of the fault, allocation and real-time
# tests (issue 6): tests/sil/alloc_count.c -> $(HOST)/lib/alloc_count.so
# (tests/sil/test_alloc.py runs navctl-node under it). Built by `make` (so `make test` has it).

ALLOC_COUNT_SO := $(HOST)/lib/alloc_count.so
# An interposer: position-independent, glibc's names (-D_GNU_SOURCE in the source), strict
# warnings like the rest of the project.
ALLOC_COUNT_CFLAGS := $(CSTD) $(OPT) -fPIC -shared

all: $(ALLOC_COUNT_SO)

$(ALLOC_COUNT_SO): tests/sil/alloc_count.c
	$(LINK)
	$(Q)$(CC) $(ALLOC_COUNT_CFLAGS) $< -o $@
