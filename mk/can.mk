# mk/can.mk - CAN FD over SocketCAN: the C codecs generated from msgs/navctl.dbc (cantools
# generate_c_source --use-round, at build time, into $(BUILD)/gen/can; nothing generated is
# committed or edited), the frame layer (firmware/frames) and the SocketCAN port
# (firmware/ports/linux/can), their tests, and the VM that gives these machines a kernel with
# vcan (sil/transport/vm.py). The objects come from the Makefile's template (mk/tree.mk).
#
# For the node: link $(CAN_OBJ).
#   make can            codecs, port objects, the CAN test programs
#   make can-vm         install what the VM needs (apt packages, kernel .deb in $(BUILD)/vm)
#   make test-can       the CAN tests (one VM boot; part of make test through tests/sil)

# make test boots the VM: qemu, udev (the guest's output), kmod (depmod), can-utils
# (candump/cansend), busybox-static (virtme-ng's initramfs). The kernel is set up by can-vm.
APT_PKGS += qemu-system-x86 udev kmod can-utils busybox-static

CANTOOLS = $(VENV)/bin/cantools
CAN_DBC := msgs/navctl.dbc
CAN_GEN_DIR := $(BUILD)/gen/can
CAN_GEN_C := $(CAN_GEN_DIR)/navctl_can.c
CAN_GEN_H := $(CAN_GEN_DIR)/navctl_can.h
CAN_SRC_DIR := firmware/ports/linux/can
# the portable frame layer (frame packing, multi-frame assembly, CRC): Linux and bare metal
FRAMES_DIR := firmware/frames
CAN_CPPFLAGS := -I$(CAN_SRC_DIR) -I$(FRAMES_DIR) -I$(CAN_GEN_DIR)

# the frame layer with its generated codec (FRAMES_SRC) and the SocketCAN port (CANPORT_SRC)
CAN_FRAMES_ALL = $(call obj,$(HOST),$(FRAMES_SRC))
CAN_PORT_OBJ := $(call obj,$(HOST),$(CANPORT_SRC))
# what a Linux program that speaks CAN links (the node, the CAN test programs)
CAN_OBJ = $(CAN_FRAMES_ALL) $(CAN_PORT_OBJ)

CAN_UNIT_BIN := $(BUILD)/test/test_can_frames
CAN_ASAN_BIN := $(BUILD)/asan/test/test_can_frames
CAN_CHECK_BIN := $(BUILD)/test/can/can_port_check
# the classic-CAN segmentation layer (firmware/frames/can_seg.c): its own cmocka test
CAN_SEG_UNIT_BIN := $(BUILD)/test/test_can_seg
CAN_SEG_ASAN_BIN := $(BUILD)/asan/test/test_can_seg
CAN_SEG_TRACE_BIN := $(BUILD)/test/can/can_seg_trace

# the cmocka frame test runs with the unit tests (valgrind) and the sanitizer tests
UNIT_BINS += $(CAN_UNIT_BIN) $(CAN_SEG_UNIT_BIN)
ASAN_BINS += $(CAN_ASAN_BIN) $(CAN_SEG_ASAN_BIN)
test-unit: $(CAN_UNIT_BIN) $(CAN_SEG_UNIT_BIN)
test-asan: $(CAN_ASAN_BIN) $(CAN_SEG_ASAN_BIN)
# the VM's programs are built with everything else (make test builds `all` before pytest)
all: $(CAN_CHECK_BIN) $(CAN_SEG_TRACE_BIN)

.PHONY: can can-gen can-vm test-can
can: $(CAN_OBJ) $(CAN_UNIT_BIN) $(CAN_SEG_UNIT_BIN) $(CAN_CHECK_BIN) $(CAN_PLANT_BIN)
can-gen: $(CAN_GEN_C)

$(CAN_GEN_C): $(CAN_DBC) | $(VENV)/.stamp
	@test -x $(CANTOOLS) || { echo "can.mk: $(CANTOOLS) missing (cantools is pinned in requirements.txt: make venv)" >&2; exit 1; }
	@rm -rf $(CAN_GEN_DIR).tmp && mkdir -p $(CAN_GEN_DIR).tmp
	$(say) GEN $(CAN_GEN_DIR)
	$(Q)$(CANTOOLS) generate_c_source --use-round --database-name navctl_can -o $(CAN_GEN_DIR).tmp $(CAN_DBC) >/dev/null
	@! grep -nE '\b(malloc|calloc|realloc|free)\b *\(' $(CAN_GEN_DIR).tmp/navctl_can.c || { echo "can.mk: generated codec uses the heap" >&2; exit 1; }
	@rm -rf $(CAN_GEN_DIR) && mv $(CAN_GEN_DIR).tmp $(CAN_GEN_DIR)
$(CAN_GEN_H): $(CAN_GEN_C) ;

# cmocka test of the frame layer: no kernel CAN needed
$(CAN_UNIT_BIN): $(HOST)/obj/tests/can/test_can_frames.o $(CAN_FRAMES_ALL) $(CORE_OBJ)
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ -lcmocka -lm -o $@

# its sanitizer build
$(CAN_ASAN_BIN): $(call obj,$(BUILD)/asan,tests/can/test_can_frames.c $(FRAMES_SRC) $(CORE_SRC))
	$(LINK)
	$(Q)$(CC) $(ASAN_CFLAGS) $^ -lcmocka -lm -o $@

$(CAN_SEG_UNIT_BIN): $(HOST)/obj/tests/can/test_can_seg.o $(CAN_FRAMES_ALL) $(CORE_OBJ)
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ -lcmocka -lm -o $@

$(CAN_SEG_ASAN_BIN): $(call obj,$(BUILD)/asan,tests/can/test_can_seg.c $(FRAMES_SRC) $(CORE_SRC))
	$(LINK)
	$(Q)$(CC) $(ASAN_CFLAGS) $^ -lcmocka -lm -o $@

# can_seg driven from stdin: the Python twin's test compares the two (tests/sil/test_can_classic_py.py)
$(CAN_SEG_TRACE_BIN): $(HOST)/obj/tests/can/can_seg_trace.o $(HOST)/obj/firmware/frames/can_seg.o
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ -o $@

# programs run inside the VM on vcan0 (tests/sil/test_can.py)
$(CAN_CHECK_BIN): $(HOST)/obj/tests/can/can_port_check.o $(CAN_OBJ) $(CORE_OBJ)
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ -lm -o $@

# the VM (kernel with vcan) for hosts whose kernel has no CAN; part of the set-up, so that
# make test and make sil find it (nothing is downloaded when it is in place)
setup: can-vm
can-vm: venv
	$(PY) -m sil.transport.vm --build $(BUILD) --prepare --check

test-can: all can can-vm
	NAVCTL_BIN=$(abspath $(HOST)/bin) $(PY) -m pytest -q tests/sil/test_can.py

# navctl-node links the CAN port (for --transport can; see the README's CAN section): the
# objects are added here, so mk/node.mk's link line ($^) picks them up.
$(HOST)/bin/navctl-node: $(CAN_OBJ)

# the C twin of the tracking plant over CAN (sil/plants/can): plant arithmetic, frame layer and
# SocketCAN port only (never the firmware's loop or core); the CAN bench and --plant-impl c
CAN_PLANT_BIN := $(HOST)/bin/navctl-tracking-plant-can
all: $(CAN_PLANT_BIN)
$(CAN_PLANT_BIN): $(call obj,$(HOST),sil/plants/can/tracking_plant_can.c sil/plants/tracking_plant.c \
                  sil/plants/mimo2_plant.c sil/plants/plant_family.c \
                  $(CAN_GEN_C) firmware/frames/can_frames.c firmware/frames/can_seg.c \
                  firmware/ports/linux/can/can_port.c)
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ -lm -o $@

# the C twins of the world plants over CAN (sil/plants/can/world_can.c: navctl-robot-plant-can,
# navctl-mecanum-plant-can): the lockstep core and physics (WORLD_PLANT_OBJ, mk/node.mk), the
# frame layer and the SocketCAN port; --plant-impl c of sil plan / sil navigate over CAN
WORLD_CAN_BINS := $(HOST)/bin/navctl-robot-plant-can $(HOST)/bin/navctl-mecanum-plant-can
all: $(WORLD_CAN_BINS)
$(WORLD_CAN_BINS): $(HOST)/bin/navctl-%-plant-can: $(HOST)/obj/sil/plants/can/%_plant_can.o \
                   $(HOST)/obj/sil/plants/can/world_can.o $(WORLD_PLANT_OBJ) \
                   $(call obj,$(HOST),$(FRAMES_SRC) firmware/ports/linux/can/can_port.c)
	$(LINK)
	$(Q)$(CC) $(HOST_CFLAGS) $^ -lm -o $@
