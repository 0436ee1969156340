/* A generic Cortex-M4F with 256 KiB of flash and 64 KiB of RAM (e.g. an STM32F4). */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}
