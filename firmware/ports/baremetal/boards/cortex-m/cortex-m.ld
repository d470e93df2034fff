/*
 * cortex-m.ld - sections of the Cortex-M images. The board's link.ld defines the FLASH and
 * RAM regions and BM_STACK_SIZE, then includes this file. Code and constants stay in flash;
 * .data is copied to RAM at reset; the stack sits at the top of the used RAM
 * (__stack_limit .. __stack_top) and is painted by the stack measurement.
 */
ENTRY(bm_reset_handler)

SECTIONS
{
    .text : {
        KEEP(*(.vectors))
        *(.text .text.*)
        *(.rodata .rodata.*)
        KEEP(*(.init)) KEEP(*(.fini))
        . = ALIGN(4);
    } > FLASH

    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

    .init_array : { KEEP(*(.preinit_array)) KEEP(*(.init_array*)) KEEP(*(.fini_array*)) } > FLASH

    .data : ALIGN(4) {
        __data_start = .;
        *(.data .data.*)
        . = ALIGN(4);
        __data_end = .;
    } > RAM AT > FLASH
    __data_load = LOADADDR(.data);

    .bss (NOLOAD) : ALIGN(4) {
        __bss_start = .;
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(4);
        __bss_end = .;
    } > RAM

    .stack (NOLOAD) : ALIGN(8) {
        __stack_limit = .;
        . += BM_STACK_SIZE;
        __stack_top = .;
    } > RAM

    /* no heap: the firmware never allocates */
    end = .;
    _end = .;
}
