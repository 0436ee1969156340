/* The replay of encoder counts through the C interface (see replay.h): what a C firmware for
   the arm does every period, from its two 16-bit encoder counters to the command. The
   estimator (dz_f32_difference_*), the controller (dz_f32_step) and the drive
   (dz_f32_drive_*) are the library's; the arm's closed forms and the counter's unwrapping are
   written here in C, in the order of operations of embedded/src/arm.rs, with the library's
   sinf/cosf (dz_f32_sin_cos), so that every output equals Rust's bit for bit.
   Freestanding C99 (compile with -ffp-contract=off: a fused multiply-add would change bits). */
#include "replay.h"
#include "deadzone.h"

#define MAGIC 0x51535A44u
#define RHO 4
#define HEADER (4 + 9 + 2 * RHO + 3)
#define RECORD (1 + RHO + 1)

/* The arm (case flex, b = 0): MgL/I, k_e/I, k_e/J [1/s^2], alpha = k_e/(I J). */
#define MGL_I (1.0f * 9.8f * 1.0f / 1.5f)
#define KE_I (10.0f / 1.5f)
#define KE_J (10.0f / 0.2f)
#define KE_IJ (10.0f / (1.5f * 0.2f))
/* One count of a 16-bit encoder: 2 pi / 65536 rad. */
#define QUANTUM (6.28318530717958647692f / 65536.0f)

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
    emit("replay_counts (C): ");
    emit(why);
    emit("\n");
    return 1;
}

static int starts_with(const char *s, const char *prefix) {
    while (*prefix) if (*s++ != *prefix++) return 0;
    return 1;
}

/* A 16-bit encoder counter unwrapped into a count since reset (embedded/src/arm.rs). */
typedef struct { uint16_t reg; int32_t count; } encoder;

static int32_t encoder_read(encoder *e, uint16_t reg) {
    int16_t delta = (int16_t)(uint16_t)(reg - e->reg);
    e->reg = reg;
    e->count += delta;
    return e->count;
}

/* xi = T(x), alpha, beta of the arm at x (embedded/src/arm.rs, `measure`). */
static int measure(const float x[4], DzMeasurementF32 *m) {
    float s, c;
    if (dz_f32_sin_cos(x[0], &s, &c) != DZ_STATUS_OK) return 1;
    m->xi[0] = x[0];
    m->xi[1] = x[1];
    m->xi[2] = -MGL_I * s - KE_I * (x[0] - x[2]);
    m->xi[3] = -MGL_I * x[1] * c - KE_I * (x[1] - x[3]);
    m->alpha = KE_IJ;
    m->beta = MGL_I * s * (x[1] * x[1] + MGL_I * c + KE_I)
              + KE_I * (x[0] - x[2]) * (KE_I + KE_J + MGL_I * c);
    return 0;
}

int dz_replay_counts(const uint8_t *seq, size_t len, dz_emit_fn emit) {
    if (len < 4 * HEADER || word(seq, 0) != MAGIC || word(seq, 1) != 2 || word(seq, 3) != RHO)
        return fail(emit, "no recorded counts (or not version 2, rho 4)");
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
    float omega_f = real(seq, 13 + 2 * RHO), v_max = real(seq, 14 + 2 * RHO);
    uint32_t delay = word(seq, 15 + 2 * RHO);

    /* The handles: caller memory, here statics. */
    static DzControllerF32 ctl;
    static DzDifferenceF32 rate[2];
    static DzDriveF32 drive;
    char msg[80];

    /* The interface refuses what it must, naming the field, before the replay. */
    if (dz_f32_drive_init(&drive, v_max, DZ_MAX_DRIVE_DELAY + 1) != DZ_STATUS_INVALID_PARAMETER ||
        dz_f32_drive_last_error(&drive, msg, sizeof msg) != DZ_STATUS_OK ||
        !starts_with(msg, "delay must be"))
        return fail(emit, "a drive delay above DZ_MAX_DRIVE_DELAY was not refused, naming delay");
    if (dz_f32_difference_init(&rate[0], -1.0f, ts) != DZ_STATUS_INVALID_PARAMETER)
        return fail(emit, "a negative omega_f was not refused");
    if (dz_f32_init(&ctl, &cfg) != DZ_STATUS_OK ||
        dz_f32_difference_init(&rate[0], omega_f, ts) != DZ_STATUS_OK ||
        dz_f32_difference_init(&rate[1], omega_f, ts) != DZ_STATUS_OK ||
        dz_f32_drive_init(&drive, v_max, delay) != DZ_STATUS_OK)
        return fail(emit, "the sequence's parameters were refused");

    char line[96];
    char *p = dec(line, steps);
    *p++ = '\n';
    *p = 0;
    emit("DZCOUNTS ");
    emit(line);
    encoder enc[2] = {{0, 0}, {0, 0}};
    DzMeasurementF32 m = {{0}, {0}, 0.0f, 0.0f, 0.0f};
    for (uint32_t k = 0; k < steps; k++) {
        size_t r = HEADER + (size_t)k * RECORD;
        uint32_t regs = word(seq, r);
        float c1 = (float)encoder_read(&enc[0], (uint16_t)(regs & 0xffffu));
        float c3 = (float)encoder_read(&enc[1], (uint16_t)(regs >> 16));
        float v1, v3;
        if (dz_f32_difference_update(&rate[0], c1, &v1) != DZ_STATUS_OK ||
            dz_f32_difference_update(&rate[1], c3, &v3) != DZ_STATUS_OK)
            return fail(emit, "dz_f32_difference_update failed");
        float x[4] = {QUANTUM * c1, QUANTUM * v1, QUANTUM * c3, QUANTUM * v3};
        if (measure(x, &m)) return fail(emit, "dz_f32_sin_cos failed");
        for (int i = 0; i < RHO; i++) m.zm[i] = real(seq, r + 1 + i);
        m.r_d = real(seq, r + 1 + RHO);
        DzStepF32 s;
        /* A refused step commands zero torque. */
        float v = dz_f32_step(&ctl, &m, ts, &s) == DZ_STATUS_OK ? s.v : 0.0f;
        float applied, u, dhat[2];
        if (dz_f32_drive_command(&drive, v, &applied) != DZ_STATUS_OK ||
            dz_f32_deadzone(d_plus, d_minus, applied, &u) != DZ_STATUS_OK ||
            dz_f32_dhat(&ctl, dhat) != DZ_STATUS_OK)
            return fail(emit, "dz_f32_drive_command, dz_f32_deadzone or dz_f32_dhat failed");
        const float out[7] = {v, applied, u, dhat[0], dhat[1], x[1], x[3]};
        p = line;
        for (int i = 0; i < 7; i++) {
            if (i) *p++ = ' ';
            p = hex(p, bits(out[i]));
        }
        *p++ = '\n';
        *p = 0;
        emit(line);

        /* Once, mid-run: a NaN sample is refused, named, and changes nothing. */
        if (k == steps / 2) {
            float before, after;
            dz_f32_difference_velocity(&rate[0], &before);
            if (dz_f32_difference_update(&rate[0], __builtin_nanf(""), &v1) !=
                    DZ_STATUS_NON_FINITE ||
                dz_f32_difference_last_error(&rate[0], msg, sizeof msg) != DZ_STATUS_OK ||
                !starts_with(msg, "m is not finite"))
                return fail(emit, "a NaN sample was not refused as DZ_STATUS_NON_FINITE, naming m");
            dz_f32_difference_velocity(&rate[0], &after);
            if (bits(before) != bits(after))
                return fail(emit, "a refused sample changed the estimator");
        }
    }
    emit("END\n");
    return 0;
}
