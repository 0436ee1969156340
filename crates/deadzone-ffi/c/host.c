/* The host C test: the recorded sequence through libdeadzone_ffi.a, built with `cc` by
   .ci/run, its output judged by `replay check` (bit for bit against Rust).
   Usage: deadzone-replay-c SEQUENCE.bin > OUTPUT */
#include <stdio.h>
#include <stdlib.h>
#include "replay.h"

static void emit(const char *text) { fputs(text, stdout); }

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: %s SEQUENCE.bin\n", argv[0]);
        return 2;
    }
    FILE *f = fopen(argv[1], "rb");
    if (!f) {
        perror(argv[1]);
        return 2;
    }
    static uint8_t seq[4u << 20];
    size_t len = fread(seq, 1, sizeof seq, f);
    fclose(f);
    return dz_replay(seq, len, emit);
}
