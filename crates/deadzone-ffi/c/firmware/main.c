/* The C firmware image: libdeadzone_ffi.a (built for thumbv7em-none-eabihf) linked into a
   bare-metal C program for an STM32F405 (qemu-system-arm -M netduinoplus2), replaying the
   recorded sequence (included by sequence.S) and printing over semihosting. No libc. */
#include <stddef.h>
#include <stdint.h>
#include "../replay.h"

extern const uint8_t dz_sequence[];
extern const uint8_t dz_sequence_end[];

/* ARM semihosting: operation in r0, argument in r1, `bkpt 0xAB`. */
static int semihost(int op, const void *arg) {
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

#define SYS_OPEN 0x01
#define SYS_WRITE 0x05
#define SYS_EXIT 0x18
#define EXIT_OK 0x20026    /* ADP_Stopped_ApplicationExit: qemu exits 0 */
#define EXIT_ERROR 0x20023 /* ADP_Stopped_RunTimeErrorUnknown: qemu exits 1 */

static char buf[4096];
static size_t used;
static int host_stdout = -1;

/* The host's stdout: the special file ":tt" opened for writing (mode 4, "w"). */
static void open_stdout(void) {
    static const char tt[] = ":tt";
    const uintptr_t args[3] = {(uintptr_t)tt, 4, sizeof tt - 1};
    host_stdout = semihost(SYS_OPEN, args);
}

static void flush(void) {
    if (host_stdout < 0) open_stdout();
    const uintptr_t args[3] = {(uintptr_t)host_stdout, (uintptr_t)buf, used};
    semihost(SYS_WRITE, args);
    used = 0;
}

static void emit(const char *text) {
    while (*text) {
        if (used == sizeof buf) flush();
        buf[used++] = *text++;
    }
}

void exit_qemu(int ok) {
    flush();
    semihost(SYS_EXIT, (const void *)(uintptr_t)(ok ? EXIT_OK : EXIT_ERROR));
    for (;;) {}
}

int main(void) {
    emit("C firmware: libdeadzone_ffi.a on a Cortex-M4F\n");
    int rc = dz_replay(dz_sequence, (size_t)(dz_sequence_end - dz_sequence), emit);
    exit_qemu(rc == 0);
    return rc;
}
