/* Bench image for QEMU mps2-an500 (Cortex-M7): everything in SSRAM1 at 0x0
 * (4 MB RAM, the ELF is loaded in place), stack at its top. */
MEMORY { RAM (rwx) : ORIGIN = 0x00000000, LENGTH = 4M }
ENTRY(m7_reset)
SECTIONS {
    .text : {
        KEEP(*(.vectors))
        *(.text*) *(.rodata*)
        . = ALIGN(8);
        __init_array_start = .; KEEP(*(.init_array*)) __init_array_end = .;
    } > RAM
    .ARM.exidx : { *(.ARM.exidx*) } > RAM
    .data : { *(.data*) } > RAM
    .bss (NOLOAD) : { __bss_start = .; *(.bss*) *(COMMON) . = ALIGN(8); __bss_end = .; } > RAM
    __stack_top = ORIGIN(RAM) + LENGTH(RAM);
    end = __bss_end; /* newlib sbrk: never called (no heap use), only linked */
}
