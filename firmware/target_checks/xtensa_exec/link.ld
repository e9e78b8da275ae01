/* Memory of QEMU's `-M sim` with the de233_fpu core: system ROM at the reset
   vector, system RAM from 0 (identity-mapped at reset). The window vectors
   sit at the reset VECBASE (0x2000); _start sets VECBASE anyway. */
ENTRY(_start)
MEMORY {
  rom (rx)  : ORIGIN = 0xFE000000, LENGTH = 4K
  ram (rwx) : ORIGIN = 0x00002000, LENGTH = 8M
}
SECTIONS {
  .reset : { KEEP(*(.ResetVector.text)) } > rom
  .vectors : { KEEP(*(.WindowVectors.text)) } > ram
  .text : { *(.literal .literal.* .text .text.*) } > ram
  .rodata : ALIGN(16) { *(.rodata .rodata.* .srodata .srodata.*) } > ram
  .init_array : ALIGN(4) {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array))
    __init_array_end = .;
  } > ram
  .data : ALIGN(16) { *(.data .data.* .sdata .sdata.*) } > ram
  .bss : ALIGN(16) { _bss_start = .; *(.bss .bss.* .sbss .sbss.* COMMON) _bss_end = .; } > ram
  _stack_top = ORIGIN(ram) + LENGTH(ram) - 64;
  /DISCARD/ : { *(.comment) *(.note*) *(.xtensa.info) *(.xt.*) *(.eh_frame*) }
}
