/* mps2-an500 (QEMU): ZBT SSRAM1 4 MB at 0x00000000 holds the vector table,
 * code and constants (the recorded stream); ZBT SSRAM2&3 4 MB at 0x20000000
 * holds .data, .bss and the stack. On a real board: FLASH and RAM (or DTCM for
 * vpms_t and the stack) from its datasheet. */
MEMORY
{
    CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

STACK_SIZE = 64K;
ENTRY(Reset_Handler)

SECTIONS
{
    .text :
    {
        KEEP(*(.vectors))
        *(.text*)
        *(.rodata*)
        . = ALIGN(8);
    } > CODE

    .ARM.exidx : { *(.ARM.exidx*) } > CODE

    .data : ALIGN(8)
    {
        __data_start__ = .;
        *(.data*)
        . = ALIGN(8);
        __data_end__ = .;
    } > RAM AT > CODE
    __data_load__ = LOADADDR(.data);

    .bss (NOLOAD) : ALIGN(8)
    {
        __bss_start__ = .;
        *(.bss*)
        *(COMMON)
        . = ALIGN(8);
        __bss_end__ = .;
    } > RAM

    .stack (NOLOAD) : ALIGN(8)
    {
        __stack_bottom__ = .;
        . += STACK_SIZE;
        __stack_top__ = .;
    } > RAM
}
