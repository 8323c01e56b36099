/*
 * Linker script for the PIC32MK1024MCM100 (DS60001519 §4 memory map), WNC board port.
 *
 * Virtual addresses (VMA) are what the CPU uses; load addresses (LMA) are physical, which is what
 * a PIC32 .hex carries and what MPLAB IPE / pic32prog program:
 *   boot flash, lower alias  kseg1 0xBFC00000  phys 0x1FC00000  reset vector, BEV vector
 *   program flash 1 MB       kseg0 0x9D000000  phys 0x1D000000  EBASE, vectors, code, rodata,
 *                                                               initial values of .data
 *   data RAM 256 KB          kseg0 0x80000000  phys 0x00000000  .data, .bss, stack (top down)
 *   configuration words     kseg1 0xBFC03FC0  phys 0x1FC03FC0  DEVCFG3..DEVCFG0 (devcfg.c)
 */
OUTPUT_FORMAT("elf32-tradlittlemips")
OUTPUT_ARCH(mips)
ENTRY(_reset)

_ebase_address = 0x9D000000;
_min_stack_size = 0x1000;

MEMORY
{
  boot_v   (rx)  : ORIGIN = 0xBFC00000, LENGTH = 0x480
  boot_p         : ORIGIN = 0x1FC00000, LENGTH = 0x480
  devcfg_v (r)   : ORIGIN = 0xBFC03FC0, LENGTH = 0x10
  devcfg_p       : ORIGIN = 0x1FC03FC0, LENGTH = 0x10
  pflash_v (rx)  : ORIGIN = 0x9D000000, LENGTH = 0x100000
  pflash_p       : ORIGIN = 0x1D000000, LENGTH = 0x100000
  ram      (rw!x): ORIGIN = 0x80000000, LENGTH = 0x40000
}

SECTIONS
{
  .reset 0xBFC00000 : { KEEP(*(.reset)) } > boot_v AT > boot_p
  .bev_excpt 0xBFC00380 : AT(0x1FC00380) { KEEP(*(.bev_handler)) } > boot_v
  .devcfg 0xBFC03FC0 : { KEEP(*(.devcfg)) } > devcfg_v AT > devcfg_p
  ASSERT(SIZEOF(.devcfg) == 0x10, "DEVCFG3..DEVCFG0 must be exactly four words")

  /* EBASE page: general exception at +0x180, interrupt vector at +0x200. */
  .vectors _ebase_address :
  {
    . = 0x180;
    KEEP(*(.gen_handler))
    . = 0x200;
    KEEP(*(.int_handler))
  } > pflash_v AT > pflash_p

  .text : ALIGN(16)
  {
    *(.text.startup)
    *(.text.exc_common)
    *(.text .text.*)
  } > pflash_v AT > pflash_p

  .rodata : ALIGN(8)
  {
    *(.rodata .rodata.*)
  } > pflash_v AT > pflash_p

  .data : ALIGN(8)
  {
    _data_start = .;
    *(.data .data.*)
    *(.sdata .sdata.*)
    . = ALIGN(4);
    _data_end = .;
  } > ram AT > pflash_p
  /* Source of the .data copy in crt0.S: the kseg0 (virtual) alias of the physical LMA. */
  _data_lma = LOADADDR(.data) + 0x80000000;

  .bss (NOLOAD) : ALIGN(8)
  {
    _bss_start = .;
    *(.bss .bss.*)
    *(.sbss .sbss.*)
    *(COMMON)
    . = ALIGN(4);
    _bss_end = .;
  } > ram

  /* Memory shared with the CAN FD module (bsp_pic32.c): whole 16-byte lines, not cleared by
   * crt0, accessed only uncached through kseg1. */
  .can_ram (NOLOAD) : ALIGN(16)
  {
    *(.can_ram)
    . = ALIGN(16);
  } > ram

  _stack_top = ORIGIN(ram) + LENGTH(ram);
  ASSERT(_stack_top - ADDR(.can_ram) - SIZEOF(.can_ram) >= _min_stack_size, "RAM: less than 4 KB left for the stack")

  /* Toolchain metadata that must not become part of a flash image. */
  /DISCARD/ : { *(.MIPS.abiflags) *(.reginfo) *(.pdr) *(.comment) *(.note*) *(.eh_frame*) *(.gnu.attributes) }
}
