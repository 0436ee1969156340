/* The replay of the recorded sequence through the C interface, shared by the host C test
   (host.c) and the C firmware image (firmware/). Formats: tests/common/sequence.rs (states,
   version 1) and tests/common/counts.rs (encoder counts, version 2). */
#ifndef DEADZONE_REPLAY_H
#define DEADZONE_REPLAY_H
#include <stddef.h>
#include <stdint.h>

/* Writes a NUL-terminated piece of the output. */
typedef void (*dz_emit_fn)(const char *text);

/* Runs the sequence `seq[0..len]` through dz_f32_*: prints "DZOUT N", one line of
   "v u dhat+ dhat-" (hexadecimal f32 bits) per step, "END". Returns 0, or non-zero when
   the sequence is malformed or a check of the interface's error handling fails (then it
   prints why). */
int dz_replay(const uint8_t *seq, size_t len, dz_emit_fn emit);

/* Runs the encoder counts `seq[0..len]` (tests/common/counts.rs) through the estimator
   (version 2: the difference estimator; version 3: the Kalman filter on the arm's model),
   the arm's forms, the controller and the drive: prints "DZCOUNTS N", one line of
   "v applied u dhat+ dhat- xhat2 xhat4" per step, "END". dz_replay calls it for a sequence
   of version 2 or 3. */
int dz_replay_counts(const uint8_t *seq, size_t len, dz_emit_fn emit);

#endif
