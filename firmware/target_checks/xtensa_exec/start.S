// Start-up of the executed-cost harness on QEMU's de233_fpu core (the
// closest to the ESP32's LX6 that QEMU has: windowed registers, the
// single-precision FPU). Not firmware: the ESP32's own start-up is ESP-IDF's.
// QEMU's `-M sim` starts at the reset vector (0xFE000000) whatever the ELF
// entry says; _start sets up the windowed ABI and calls harness_main.
// Exit and output go through `simcall` semihosting (run with -semihosting);
// llvm-mc has no mnemonic for it, so its bytes are given.
  .macro SIMCALL
  .byte 0x00, 0x51, 0x00
  .endm

  .section .ResetVector.text, "ax"
  .global _ResetVector
_ResetVector:
  j 1f
  .p2align 2
.Llit_start:
  .long _start
1:
  l32r a0, .Llit_start
  jx a0

// The window spill and fill handlers at VECBASE: the architecture's save
// area layout (a0..a3 of a frame below the stack pointer of the frame it
// called, a4.. at the bottom of its own frame).
  .section .WindowVectors.text, "ax"
  .global _WindowVectors
_WindowVectors:
  .org 0x000  // WindowOverflow4
  s32e a0, a5, -16
  s32e a1, a5, -12
  s32e a2, a5, -8
  s32e a3, a5, -4
  rfwo
  .org 0x040  // WindowUnderflow4
  l32e a0, a5, -16
  l32e a1, a5, -12
  l32e a2, a5, -8
  l32e a3, a5, -4
  rfwu
  .org 0x080  // WindowOverflow8
  s32e a0, a9, -16
  l32e a0, a1, -12
  s32e a1, a9, -12
  s32e a2, a9, -8
  s32e a3, a9, -4
  s32e a4, a0, -32
  s32e a5, a0, -28
  s32e a6, a0, -24
  s32e a7, a0, -20
  rfwo
  .org 0x0C0  // WindowUnderflow8
  l32e a1, a9, -12
  l32e a0, a9, -16
  l32e a7, a1, -12
  l32e a2, a9, -8
  l32e a4, a7, -32
  l32e a3, a9, -4
  l32e a5, a7, -28
  l32e a6, a7, -24
  l32e a7, a7, -20
  rfwu
  .org 0x100  // WindowOverflow12
  s32e a0, a13, -16
  l32e a0, a1, -12
  s32e a1, a13, -12
  s32e a2, a13, -8
  s32e a3, a13, -4
  s32e a4, a0, -48
  s32e a5, a0, -44
  s32e a6, a0, -40
  s32e a7, a0, -36
  s32e a8, a0, -32
  s32e a9, a0, -28
  s32e a10, a0, -24
  s32e a11, a0, -20
  rfwo
  .org 0x140  // WindowUnderflow12
  l32e a1, a13, -12
  l32e a0, a13, -16
  l32e a11, a1, -12
  l32e a2, a13, -8
  l32e a4, a11, -48
  l32e a8, a11, -32
  l32e a3, a13, -4
  l32e a5, a11, -44
  l32e a6, a11, -40
  l32e a7, a11, -36
  l32e a9, a11, -28
  l32e a10, a11, -24
  l32e a11, a11, -20
  rfwu
  // Every other exception (illegal instruction, load/store error, an
  // interrupt we never enable) ends the run with exit code 3.
  .org 0x300  // KernelException
  j _harness_fault
  .org 0x340  // UserException: the Alloca cause (5) is handled, anything else ends the run
  wsr.excsave1 a0
  rsr.exccause a0
  addi a0, a0, -5
  beqz a0, _alloca_exception
  j _harness_fault
  .org 0x3C0  // DoubleException
  j _harness_fault
// MOVSP found its caller's frame spilled (LLVM moves the stack pointer for
// calls that pass arguments on the stack). As the architecture intends, the
// handler reloads that frame: it rotates back to the caller and runs the
// matching underflow handler, whose RFWU returns to the MOVSP with PS.OWB
// pointing at the faulting window again.
_alloca_exception:
  rsr.windowbase a0
  rotw -1
  rsr.ps a2
  extui a3, a2, 8, 4   // PS.OWB
  xor a3, a3, a4       // a4: the WINDOWBASE read above
  rsr.excsave1 a4      // the faulting frame's a0
  slli a3, a3, 8
  xor a2, a2, a3
  wsr.ps a2
  rsync
  bbci a4, 31, .Lunderflow4
  rotw -1
  bbci a8, 30, .Lunderflow8
  rotw -1
  j .Lunderflow12
.Lunderflow4:
  j _WindowVectors + 0x40
.Lunderflow8:
  j _WindowVectors + 0xC0
.Lunderflow12:
  j _WindowVectors + 0x140
_harness_fault:
  movi a2, 1
  movi a3, 3
  SIMCALL
3:
  j 3b

  .text
  .p2align 2
.Llit_vectors:
  .long _WindowVectors
.Llit_stack:
  .long _stack_top
.Llit_main:
  .long harness_main
.Llit_ps:
  .long 0x40020       // PS: WOE (windowed calls), UM, interrupt level 0
  .global _start
  .p2align 2
_start:
  movi a0, 0
  l32r a2, .Llit_vectors
  wsr.vecbase a2
  movi a2, 0
  wsr.windowbase a2
  rsync
  movi a2, 1
  wsr.windowstart a2
  rsync
  movi a2, 1          // CPENABLE bit 0: the FPU
  wsr.cpenable a2
  rsync
  l32r a1, .Llit_stack
  l32r a2, .Llit_ps   // (a literal: llvm-mc's own literal for a wide movi misplaces the others)
  wsr.ps a2
  rsync
  l32r a4, .Llit_main
  callx4 a4
  mov a3, a6          // harness_main's return value: the exit code
  movi a2, 1          // SYS_exit
  SIMCALL
7:
  j 7b

// harness_exit(int code): SYS_exit, the run's exit status.
  .p2align 2
  .global harness_exit
harness_exit:
  entry a1, 32
  mov a3, a2
  movi a2, 1
  SIMCALL
8:
  j 8b

// harness_write(const char* buf, int len): SYS_write to stdout.
  .p2align 2
  .global harness_write
harness_write:
  entry a1, 32
  mov a5, a3
  mov a4, a2
  movi a3, 1
  movi a2, 4
  SIMCALL
  retw

// snprintf(buf, cap, fmt, ...): the first three variable arguments (a5..a7)
// as an array for harness_format (runtime.c).
  .p2align 2
.Llit_format:
  .long harness_format
  .p2align 2
  .global snprintf
snprintf:
  entry a1, 48
  s32i a5, a1, 16
  s32i a6, a1, 20
  s32i a7, a1, 24
  mov a10, a2
  mov a11, a3
  mov a12, a4
  addi a13, a1, 16
  l32r a8, .Llit_format
  callx8 a8
  mov a2, a10
  retw

// The scenario markers: counting starts when harness_mark_begin returns and
// stops at the entry of harness_mark_end. Empty and out of line on purpose.
  .p2align 2
  .global harness_mark_begin
harness_mark_begin:
  entry a1, 16
  retw
  .p2align 2
  .global harness_mark_end
harness_mark_end:
  entry a1, 16
  retw
