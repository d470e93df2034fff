/*
 * riscv32.ld - sections of the RV32 images. The board's link.ld defines FLASH, RAM and
 * BM_STACK_SIZE, then includes this file. TLS (.tdata/.tbss, picolibc's errno) is one block
 * at tp = __tdata_start; .tbss is reserved at the start of .bss and zeroed with it.
 */
ENTRY(_start)

SECTIONS
{
    .text : {
        KEEP(*(.text.start))
        *(.text .text.*)
        . = ALIGN(8);
    } > FLASH

    .rodata : {
        *(.rodata .rodata.*)
        *(.srodata .srodata.*)
        KEEP(*(.init_array*)) KEEP(*(.fini_array*))
        . = ALIGN(8);
    } > FLASH

    .data : ALIGN(8) {
        __data_start = .;
        *(.data .data.*)
        . = ALIGN(8);
        PROVIDE(__global_pointer$ = . + 0x800);
        *(.sdata .sdata.*)
        . = ALIGN(8);
        __data_end = .;
    } > RAM AT > FLASH
    __data_load = LOADADDR(.data);

    .tdata : ALIGN(8) {
        __tdata_start = .;
        *(.tdata .tdata.*)
        . = ALIGN(8);
        __tdata_end = .;
    } > RAM AT > FLASH
    __tdata_load = LOADADDR(.tdata);

    .tbss : ALIGN(8) {
        __tbss_start = .;
        *(.tbss .tbss.*)
        *(.tcommon)
    } > RAM

    .bss (NOLOAD) : ALIGN(8) {
        __bss_start = .;
        . += SIZEOF(.tbss);
        *(.sbss .sbss.*)
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(8);
        __bss_end = .;
    } > RAM
    ASSERT(__bss_start == __tbss_start, "the TLS .tbss block must start .bss")

    .stack (NOLOAD) : ALIGN(16) {
        __stack_limit = .;
        . += BM_STACK_SIZE;
        __stack_top = .;
    } > RAM

    end = .;
    _end = .;
}
