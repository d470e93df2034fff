# mk/tree.mk - the one template that builds any source list into any build tree, and the quiet
# output. Included first by the Makefile (the other mk/*.mk use it).
#
#   $(call obj,TREE,SOURCES)      the objects of SOURCES in TREE (TREE/obj/<source path>.o)
#   $(eval $(call TREE_RULES,TREE,CC,CFLAGS,OSDEFS,PLANTDEFS,ORDER))
#       one pattern rule TREE/obj/%.o: %.c compiling with CC and CFLAGS (code generation,
#       warnings, defines of the tree) plus the flags of the source's library (lib_flags):
#       OSDEFS go to hosted sources (the Linux port, sil/, tests/, tools/; empty for a
#       freestanding tree), PLANTDEFS to the plant twins (sil/plants), ORDER are order-only
#       prerequisites (generated headers).
# Include paths follow the include direction core <- loop <- frames <- ports: a library's
# sources see its own headers and those of the layers below, never above (tests/check_core.sh
# checks the same on the sources); only sil/, tests/ and tools/ see sil/.
#
# Output: one line per program or image ("  LINK build/host/bin/navctl-node"), one per
# generated codec ("  GEN ..."); V=1 prints every command instead.
ifeq ($(V),1)
Q :=
say = @:
else
Q := @
say = @printf '  %-5s %s\n'
endif
# the first recipe line of a program or image
LINK = @mkdir -p $(@D)$(if $(Q),; printf '  LINK  %s\n' '$@')

obj = $(patsubst %.c,$(1)/obj/%.o,$(2))

INC_core = -Ifirmware/core
INC_loop = $(INC_core) -Ifirmware/loop
INC_frames = $(INC_loop) -Ifirmware/frames -I$(CAN_GEN_DIR)
INC_port = $(INC_frames) -Ifirmware/ports/linux -Ifirmware/ports/linux/can
INC_bm = $(INC_frames) -Ifirmware/ports/baremetal
# sil/, tests/, tools/: every firmware header, the plant twins, the simulators, the wire
# formats (msgs/navctl: LCM channel names), the test helpers
INC_sil = $(INC_port) -Ifirmware/ports/baremetal -Isil/plants -Isil/sim -Imsgs/navctl -Itests/target -Itests/fuzz

# lib_flags(SOURCE,OSDEFS,PLANTDEFS): the flags of the library SOURCE belongs to
lib_flags = $(strip \
  $(if $(filter firmware/core/%,$(1)),$(INC_core),\
  $(if $(filter firmware/loop/%,$(1)),$(INC_loop),\
  $(if $(filter firmware/frames/% $(CAN_GEN_DIR)/%,$(1)),$(INC_frames),\
  $(if $(filter firmware/ports/baremetal/%,$(1)),$(INC_bm),\
  $(if $(filter firmware/ports/linux/node/%,$(1)),$(2) $(INC_port) $(LCM_CPPFLAGS),\
  $(if $(filter firmware/%,$(1)),$(2) $(INC_port) $(VERSION_DEF),\
  $(if $(filter $(LCM_GEN_C)/%,$(1)),-w $(LCM_CPPFLAGS),\
  $(if $(filter sil/plants/lcm/% tools/bench/lcm/% tests/lcm/%,$(1)),$(2) $(INC_sil) -Ifirmware/ports/linux/node $(VERSION_DEF) $(LCM_CPPFLAGS),\
  $(2) $(INC_sil) $(VERSION_DEF) $(if $(filter sil/plants/%,$(1)),$(3)))))))))))

define TREE_RULES
$(1)/obj/%.o: %.c | $(6)
	@mkdir -p $$(@D)
	$$(Q)$(2) $(3) $$(call lib_flags,$$<,$(4),$(5)) -MMD -MP -c $$< -o $$@
endef
