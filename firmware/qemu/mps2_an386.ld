/* Linker script for ADA's firmware on QEMU's mps2-an386 (Cortex-M4, AN386 FPGA image).
 *
 * The board has 4 MB of ZBT SSRAM1 at 0x00000000 (code, reset vector at 0) and 4 MB of
 * ZBT SSRAM2/3 at 0x20000000 (data). We give the image only what a Teensy 3.1
 * (MK20DX256) has, 256 KB of flash and 64 KB of RAM, so a build that links here also
 * fits the real board's memories; the link fails if it does not.
 * .data is loaded in "flash" and copied to RAM by Reset_Handler, as on the real part.
 */
ENTRY(Reset_Handler)

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 256K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 64K
}

/* The stack grows down from the top of RAM; at least this much must stay free of
 * static data (the measured high-water mark is reported at run time). */
__stack_min_size = 8K;

SECTIONS
{
    .isr_vector : ALIGN(4)
    {
        KEEP(*(.isr_vector))
    } > FLASH

    .text : ALIGN(4)
    {
        *(.text .text.*)
        *(.rodata .rodata.*)
        KEEP(*(.init)) KEEP(*(.fini))
        . = ALIGN(4);
        __init_array_start = .;
        KEEP(*(SORT(.init_array.*)))
        KEEP(*(.init_array))
        __init_array_end = .;
        . = ALIGN(4);
    } > FLASH

    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
    .ARM.exidx : {
        __exidx_start = .;
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
        __exidx_end = .;
    } > FLASH

    .data : ALIGN(4)
    {
        __data_start = .;
        *(.data .data.*)
        . = ALIGN(4);
        __data_end = .;
    } > RAM AT > FLASH
    __data_load = LOADADDR(.data);

    /* Emulated EEPROM and persistent store: not cleared by Reset_Handler and not part
     * of the loaded image, so they survive the firmware's own reboot (SYSRESETREQ), as
     * the Teensy's EEPROM and flash do. */
    .noinit (NOLOAD) : ALIGN(4)
    {
        *(.noinit .noinit.*)
        . = ALIGN(4);
    } > RAM

    .bss (NOLOAD) : ALIGN(4)
    {
        __bss_start = .;
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(8);
        __bss_end = .;
    } > RAM

    __stack_top = ORIGIN(RAM) + LENGTH(RAM);
    __stack_limit = __bss_end;
    ASSERT(__stack_top - __bss_end >= __stack_min_size,
           "static RAM leaves less than __stack_min_size for the stack")

    /DISCARD/ : { *(.ARM.attributes) }
}
