/* QEMU mps2-an500 (Cortex-M7): the code memory is ZBT SSRAM1, 4 MiB at
   0x00000000 (QEMU loads the ELF there and boots from its vector table at 0),
   the data memory ZBT SSRAM2/3, 4 MiB at 0x20000000. QEMU models both as RAM;
   "FLASH" is the read-only image (vectors, code, constants, the replay data). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
