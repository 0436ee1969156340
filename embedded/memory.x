/* STM32F405/407 (e.g. the Netduino Plus 2 that QEMU emulates, an STM32F4-Discovery):
   1 MiB of flash and the 128 KiB of contiguous SRAM1+SRAM2 (the 64 KiB CCM is not used). */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
