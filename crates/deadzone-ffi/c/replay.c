/* See replay.h. Freestanding C99: no libc beyond <stddef.h>/<stdint.h>, so the same file
   builds for the host and for a bare Cortex-M4F. */
#include "replay.h"
#include "deadzone.h"

#define MAGIC 0x51535A44u
#define RHO 4
#define HEADER (4 + 9 + 2 * RHO)
#define RECORD (2 * RHO + 3)

static uint32_t word(const uint8_t *seq, size_t i) {
    const uint8_t *b = seq + 4 * i;
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}

static float real(const uint8_t *seq, size_t i) {
    union { uint32_t u; float f; } x;
    x.u = word(seq, i);
    return x.f;
}

static uint32_t bits(float f) {
    union { uint32_t u; float f; } x;
    x.f = f;
    return x.u;
}

static char *hex(char *p, uint32_t x) {
    for (int i = 7; i >= 0; i--) {
        unsigned n = (x >> (4 * i)) & 0xf;
        *p++ = (char)(n < 10 ? '0' + n : 'a' + n - 10);
    }
    return p;
}

static char *dec(char *p, uint32_t x) {
    char t[10];
    int n = 0;
    do { t[n++] = (char)('0' + x % 10); x /= 10; } while (x);
    while (n) *p++ = t[--n];
    return p;
}

static int fail(dz_emit_fn emit, const char *why) {
    emit("replay (C): ");
    emit(why);
    emit("\n");
    return 1;
}

static int starts_with(const char *s, const char *prefix) {
    while (*prefix) if (*s++ != *prefix++) return 0;
    return 1;
}

int dz_replay(const uint8_t *seq, size_t len, dz_emit_fn emit) {
    if (len >= 8 && word(seq, 0) == MAGIC && (word(seq, 1) == 2 || word(seq, 1) == 3))
        return dz_replay_counts(seq, len, emit);
    if (len < 4 * HEADER || word(seq, 0) != MAGIC || word(seq, 1) != 1 || word(seq, 3) != RHO)
        return fail(emit, "no recorded sequence (or not version 1, rho 4)");
    uint32_t steps = word(seq, 2);
    if (len != 4 * (size_t)(HEADER + steps * RECORD))
        return fail(emit, "the sequence's length does not match its header");
    float ts = real(seq, 4);
    DzConfigF32 cfg = dz_f32_default_config();
    cfg.rho = RHO;
    cfg.mode = DZ_MODE_ADAPTIVE;
    cfg.alpha_min = real(seq, 5);
    cfg.gamma[0] = real(seq, 6);
    cfg.gamma[1] = real(seq, 7);
    cfg.k_e = real(seq, 8);
    cfg.dhat0[0] = real(seq, 9);
    cfg.dhat0[1] = real(seq, 10);
    float d_plus = real(seq, 11), d_minus = real(seq, 12);
    for (int i = 0; i < RHO; i++) {
        cfg.f[i] = real(seq, 13 + i);
        cfg.pb[i] = real(seq, 13 + RHO + i);
    }
    static DzControllerF32 ctl; /* the handle: caller memory, here a static */

    /* The interface refuses what it must, before the replay. */
    DzMeasurementF32 m = {{0}, {0}, 1.0f, 0.0f, 0.0f};
    if (dz_f32_step(&ctl, &m, ts, NULL) != DZ_STATUS_NOT_INITIALIZED)
        return fail(emit, "an uninitialized handle was not refused");
    if (dz_f32_init(NULL, &cfg) != DZ_STATUS_NULL_POINTER)
        return fail(emit, "a null handle was not refused");
    DzConfigF32 bad = cfg;
    bad.rho = 7;
    if (dz_f32_init(&ctl, &bad) != DZ_STATUS_INVALID_RHO)
        return fail(emit, "rho = 7 was not refused");
    if (dz_f32_init(&ctl, &cfg) != DZ_STATUS_OK)
        return fail(emit, "dz_f32_init refused the sequence's parameters");

    char line[64];
    char *p = line;
    p = dec(p, steps);
    *p++ = '\n';
    *p = 0;
    emit("DZOUT ");
    emit(line);
    for (uint32_t k = 0; k < steps; k++) {
        size_t r = HEADER + (size_t)k * RECORD;
        for (int i = 0; i < RHO; i++) {
            m.xi[i] = real(seq, r + i);
            m.zm[i] = real(seq, r + RHO + i);
        }
        m.alpha = real(seq, r + 2 * RHO);
        m.beta = real(seq, r + 2 * RHO + 1);
        m.r_d = real(seq, r + 2 * RHO + 2);
        DzStepF32 s;
        float u, dhat[2];
        if (dz_f32_step(&ctl, &m, ts, &s) != DZ_STATUS_OK) {
            emit("error 1\n");
            continue;
        }
        if (dz_f32_deadzone(d_plus, d_minus, s.v, &u) != DZ_STATUS_OK ||
            dz_f32_dhat(&ctl, dhat) != DZ_STATUS_OK)
            return fail(emit, "dz_f32_deadzone or dz_f32_dhat failed");
        p = hex(line, bits(s.v));
        *p++ = ' ';
        p = hex(p, bits(u));
        *p++ = ' ';
        p = hex(p, bits(dhat[0]));
        *p++ = ' ';
        p = hex(p, bits(dhat[1]));
        *p++ = '\n';
        *p = 0;
        emit(line);

        /* Once, mid-run: a NaN measurement is refused, named, and changes nothing. */
        if (k == steps / 2) {
            DzMeasurementF32 nan = m;
            float before[2], after[2];
            nan.xi[2] = __builtin_nanf("");
            dz_f32_dhat(&ctl, before);
            if (dz_f32_step(&ctl, &nan, ts, &s) != DZ_STATUS_NON_FINITE)
                return fail(emit, "a NaN in xi[2] was not refused as DZ_STATUS_NON_FINITE");
            char msg[80];
            if (dz_f32_last_error(&ctl, msg, sizeof msg) != DZ_STATUS_OK ||
                !starts_with(msg, "xi[2] is not finite"))
                return fail(emit, "dz_f32_last_error did not name xi[2]");
            dz_f32_dhat(&ctl, after);
            if (bits(before[0]) != bits(after[0]) || bits(before[1]) != bits(after[1]))
                return fail(emit, "a refused step changed dhat");
        }
    }
    emit("END\n");
    return 0;
}
