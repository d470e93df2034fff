# mk/node.mk - the node (navctl-node: tracking and planner modes), the C twin of the LCM tracking plant
# (navctl-tracking-plant) and the LCM codecs generated from msgs/navctl/*.lcm (lcm-gen, at
# build time, into $(BUILD)/gen/lcm; nothing generated is committed or edited).
# LCM comes from the venv's PyPI wheel (lcm==1.5.3): headers, liblcm.a and lcm-gen live in its
# site-packages; asked from the venv's Python at recipe time (after the venv exists).

APT_PKGS += libglib2.0-0 iproute2 util-linux

LCM_SP = $(shell $(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
LCM_GEN_DIR := $(BUILD)/gen/lcm
LCM_GEN_C := $(LCM_GEN_DIR)/c
LCM_GEN_PY := $(LCM_GEN_DIR)/python
LCM_MSGS := $(wildcard msgs/navctl/*.lcm)
LCM_TYPES := $(basename $(notdir $(LCM_MSGS)))
LCM_GEN_SRC := $(patsubst %,$(LCM_GEN_C)/navctl_%.c,$(LCM_TYPES))
LCM_GEN_OBJ = $(call obj,$(HOST),$(LCM_GEN_SRC))
LCM_STAMP := $(LCM_GEN_DIR)/.stamp

# the LCM headers and library (generated code is compiled with -w: its warnings are not ours)
LCM_CPPFLAGS = -isystem $(LCM_SP)/include -isystem $(LCM_GEN_C) -Imsgs/navctl -Ifirmware/ports/linux/node
LCM_LIBS = $(LCM_SP)/lib/liblcm.a -l:libglib-2.0.so.0 -pthread

NODE_OBJ := $(call obj,$(HOST),$(NODE_SRC))
LCM_PLANT_SRC := sil/plants/lcm/tracking_plant_lcm.c
LCM_PLANT_OBJ := $(call obj,$(HOST),$(LCM_PLANT_SRC))
NODE_BIN := $(HOST)/bin/navctl-node
LCM_PLANT_BIN := $(HOST)/bin/navctl-tracking-plant
WORLD_LCM_BINS := $(HOST)/bin/navctl-robot-plant $(HOST)/bin/navctl-mecanum-plant

.PHONY: lcm-gen
all: $(NODE_BIN) $(LCM_PLANT_BIN) $(WORLD_LCM_BINS) $(LCM_STAMP)
lcm-gen: $(LCM_STAMP)

# One lcm-gen run writes the C and the Python codecs of every type.
$(LCM_STAMP): $(LCM_MSGS) $(VENV)/.stamp
	@rm -rf $(LCM_GEN_C) $(LCM_GEN_PY)
	@mkdir -p $(LCM_GEN_C) $(LCM_GEN_PY)
	$(say) GEN $(LCM_GEN_DIR)
	$(Q)$(LCM_SP)/bin/lcm-gen -c --c-no-pubsub --c-cpath $(LCM_GEN_C) --c-hpath $(LCM_GEN_C) $(LCM_MSGS)
	$(Q)$(LCM_SP)/bin/lcm-gen -p --ppath $(LCM_GEN_PY) $(LCM_MSGS)
	@touch $@

$(LCM_GEN_SRC): $(LCM_STAMP) ;

# The planner mode reads its task with the scenario loader (PORT_SRC: cli, json, scenario).
$(NODE_BIN): $(NODE_OBJ) $(PORT_OBJ) $(LCM_GEN_OBJ) $(LOOP_OBJ) $(CORE_OBJ)
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ $(LCM_LIBS) -lm -o $@

# The plant links the plant twin and the codecs, never the firmware.
$(LCM_PLANT_BIN): $(LCM_PLANT_OBJ) $(HOST)/obj/sil/plants/tracking_plant.o $(HOST)/obj/sil/plants/mimo2_plant.o \
                 $(HOST)/obj/sil/plants/plant_family.o $(LCM_GEN_OBJ)
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ $(LCM_LIBS) -lm -o $@

# navctl-robot-plant, navctl-mecanum-plant: one LCM process (world_lcm.c), two programs
$(WORLD_LCM_BINS): $(HOST)/bin/navctl-%-plant: $(HOST)/obj/sil/plants/lcm/%_plant_lcm.o $(HOST)/obj/sil/plants/lcm/world_lcm.o \
                            $(WORLD_PLANT_OBJ) $(LCM_GEN_OBJ)
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ $(LCM_LIBS) -lm -o $@

# cmocka test of the pure LCM codec (no bus): with the unit tests (valgrind) and the sanitizers
LCM_UNIT_BIN := $(BUILD)/test/test_lcm_codec
LCM_ASAN_BIN := $(BUILD)/asan/test/test_lcm_codec
UNIT_BINS += $(LCM_UNIT_BIN)
ASAN_BINS += $(LCM_ASAN_BIN)
test-unit: $(LCM_UNIT_BIN)
test-asan: $(LCM_ASAN_BIN)
$(LCM_UNIT_BIN): $(HOST)/obj/tests/lcm/test_lcm_codec.o $(HOST)/obj/firmware/ports/linux/node/lcm_codec.o \
                 $(LCM_GEN_OBJ)
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ -lcmocka -lm -o $@
$(LCM_ASAN_BIN): $(call obj,$(BUILD)/asan,tests/lcm/test_lcm_codec.c firmware/ports/linux/node/lcm_codec.c $(LCM_GEN_SRC))
	$(LINK)
	$(Q)$(CC) $(ASAN_CFLAGS) $^ -lcmocka -lm -o $@

# Bare LCM ping-pong (the baseline of the SIL benchmark, tools/bench/sil.py).
PINGPONG_BIN := $(HOST)/bin/navctl-lcm-pingpong
all: $(PINGPONG_BIN)
$(PINGPONG_BIN): $(HOST)/obj/tools/bench/lcm/lcm_pingpong.o
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ $(LCM_LIBS) -lm -o $@
