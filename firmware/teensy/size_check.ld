/* Linker script of the SIZE CHECK of ADA's Teensy 3.1 build (not used by Teensyduino,
 * which links with its own mk20dx256.ld). The memories are the MK20DX256's: program
 * flash from 0 (256 KB, of which the top 8 KB hold the parameter/signing store:
 * ftfl_flash.h) and 64 KB of SRAM (0x1FFF8000..0x20007FFF). Teensyduino's own code is
 * not linked here (its functions are left unresolved): its share is added as an
 * estimate by ada_ground/sitl/armbuild.py. */
ENTRY(setup)

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 256K - 8K
    RAM   (rwx) : ORIGIN = 0x1FFF8000, LENGTH = 64K
}

SECTIONS
{
    .text : ALIGN(4)
    {
        KEEP(*(.init_array .init_array.*))
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

    /* FASTRUN functions (the flash programming routine) run from RAM. */
    .fastrun : ALIGN(4) { *(.fastrun*) . = ALIGN(4); } > RAM AT > FLASH
    .data : ALIGN(4) { *(.data .data.*) . = ALIGN(4); } > RAM AT > FLASH
    .bss (NOLOAD) : ALIGN(4) { *(.bss .bss.*) *(COMMON) . = ALIGN(4); } > RAM

    /DISCARD/ : { *(.ARM.attributes) }
}
