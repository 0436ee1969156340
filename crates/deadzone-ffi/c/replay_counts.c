/* The replay of encoder counts through the C interface (see replay.h): what a C firmware for
   the arm does every period, from its two 16-bit encoder counters to the command. The
   estimator (dz_f32_difference_*, or for a sequence of version 3 the Kalman filter
   dz_f32_kalman_* on the arm's model written here), the controller (dz_f32_step) and the drive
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
/* Version 3: the Kalman filter's p0_sd[4], input_sd, disturbance_sd, substeps. */
#define EKF_WORDS 7
#define E 5

/* The arm (case flex, b = 0): MgL/I, k_e/I, k_e/J [1/s^2], alpha = k_e/(I J). */
#define MGL_I (1.0f * 9.8f * 1.0f / 1.5f)
#define KE_I (10.0f / 1.5f)
#define KE_J (10.0f / 0.2f)
#define KE_IJ (10.0f / (1.5f * 0.2f))
/* The motor's inertia J [kg m^2]: g = [0, 0, 0, 1/J]. */
#define J 0.2f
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

/* f(x) + g u of the arm (embedded/src/arm.rs, `dynamics`). */
static int dynamics(const float x[4], float u, float out[4]) {
    float s, c;
    if (dz_f32_sin_cos(x[0], &s, &c) != DZ_STATUS_OK) return 1;
    float dq = x[0] - x[2];
    out[0] = x[1];
    out[1] = -s * MGL_I - dq * KE_I;
    out[2] = x[3];
    out[3] = dq * KE_J + u / J;
    return 0;
}

/* The Kalman filter of embedded/src/arm.rs (`Ekf`) on the C interface's filter. */
typedef struct {
    DzKalmanF32 kf;
    float q[E * E], r, ts;
    uint32_t substeps;
    int started;
} ekf;

/* x_hat of the arm after the counts c1, c3, with `believed` [N m] held over the period. */
static int ekf_estimate(ekf *e, float c1, float c3, float believed, float x_out[4]) {
    float z[E];
    if (dz_f32_kalman_state(&e->kf, z, NULL) != DZ_STATUS_OK) return 1;
    if (e->started) {
        /* The model's step: RK4 (deadzone_core::rk4::rk4_step), `substeps` steps. */
        float u = believed + z[4], h = e->ts / (float)e->substeps;
        float y[4] = {z[0], z[1], z[2], z[3]};
        for (uint32_t j = 0; j < e->substeps; j++) {
            float k1[4], k2[4], k3[4], k4[4], t[4];
            float half = h / 2.0f, sixth = h / (2.0f * (2.0f + 1.0f));
            if (dynamics(y, u, k1)) return 1;
            for (int i = 0; i < 4; i++) t[i] = y[i] + half * k1[i];
            if (dynamics(t, u, k2)) return 1;
            for (int i = 0; i < 4; i++) t[i] = y[i] + half * k2[i];
            if (dynamics(t, u, k3)) return 1;
            for (int i = 0; i < 4; i++) t[i] = y[i] + h * k3[i];
            if (dynamics(t, u, k4)) return 1;
            for (int i = 0; i < 4; i++)
                y[i] = y[i] + sixth * (k1[i] + 2.0f * k2[i] + 2.0f * k3[i] + k4[i]);
        }
        /* Phi = [I + A T + (A T)^2/2, T (I + A T/2) g; 0, 1], A at x_hat (`jacobian`). */
        float s, c;
        if (dz_f32_sin_cos(z[0], &s, &c) != DZ_STATUS_OK) return 1;
        const float a[4][4] = {{0.0f, 1.0f, 0.0f, 0.0f},
                               {-MGL_I * c - KE_I, 0.0f, KE_I, 0.0f},
                               {0.0f, 0.0f, 0.0f, 1.0f},
                               {KE_J, 0.0f, -KE_J, 0.0f}};
        const float g[4] = {0.0f, 0.0f, 0.0f, 1.0f / J};
        float at[4][4], phi[E * E] = {0};
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) at[i][j] = a[i][j] * e->ts;
        for (int i = 0; i < 4; i++) {
            float ag = 0.0f;
            for (int j = 0; j < 4; j++) {
                float sq = 0.0f;
                for (int l = 0; l < 4; l++) sq += at[i][l] * at[l][j];
                phi[i * E + j] = (i == j ? 1.0f : 0.0f) + at[i][j] + 0.5f * sq;
                ag += at[i][j] * g[j];
            }
            phi[i * E + 4] = e->ts * (g[i] + 0.5f * ag);
        }
        phi[E * E - 1] = 1.0f;
        const float pred[E] = {y[0], y[1], y[2], y[3], z[4]};
        if (dz_f32_kalman_predict(&e->kf, pred, phi, e->q) != DZ_STATUS_OK) return 1;
        if (dz_f32_kalman_state(&e->kf, z, NULL) != DZ_STATUS_OK) return 1;
    }
    e->started = 1;
    /* The encoders: m = q c, H rows e1 and e3, r = q^2/12. */
    const float residual[2] = {QUANTUM * c1 - z[0], QUANTUM * c3 - z[2]};
    const float hrow[2 * E] = {1.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f};
    const float r[2] = {e->r, e->r};
    if (dz_f32_kalman_update(&e->kf, 2, residual, hrow, r) != DZ_STATUS_OK) return 1;
    if (dz_f32_kalman_state(&e->kf, z, NULL) != DZ_STATUS_OK) return 1;
    for (int i = 0; i < 4; i++) x_out[i] = z[i];
    return 0;
}

static int ekf_init(ekf *e, const uint8_t *seq, float ts) {
    float dsd = real(seq, HEADER + 5), isd = real(seq, HEADER + 4), gj = 1.0f / J;
    float dvar = dsd * dsd, x0[E] = {0}, p0[E * E] = {0};
    for (int i = 0; i < 4; i++) {
        float sd = real(seq, HEADER + i);
        p0[i * E + i] = sd * sd;
    }
    p0[E * E - 1] = dvar;
    for (int i = 0; i < E * E; i++) e->q[i] = 0.0f;
    e->q[3 * E + 3] = ts * ts * (isd * isd) * (gj * gj);
    e->q[E * E - 1] = dvar;
    e->r = QUANTUM * QUANTUM / 12.0f;
    e->ts = ts;
    e->substeps = word(seq, HEADER + 6);
    e->started = 0;
    if (e->substeps == 0) return 1;
    return dz_f32_kalman_init(&e->kf, E, x0, p0) != DZ_STATUS_OK;
}

int dz_replay_counts(const uint8_t *seq, size_t len, dz_emit_fn emit) {
    uint32_t version = len >= 8 ? word(seq, 1) : 0;
    if (len < 4 * HEADER || word(seq, 0) != MAGIC || (version != 2 && version != 3) ||
        word(seq, 3) != RHO)
        return fail(emit, "no recorded counts (or not version 2 or 3, rho 4)");
    size_t header = version == 3 ? HEADER + EKF_WORDS : HEADER;
    uint32_t steps = word(seq, 2);
    if (len < 4 * header || len != 4 * (size_t)(header + steps * RECORD))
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
    static ekf kalman;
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
        dz_f32_drive_init(&drive, v_max, delay) != DZ_STATUS_OK ||
        (version == 3 && ekf_init(&kalman, seq, ts)))
        return fail(emit, "the sequence's parameters were refused");

    char line[96];
    char *p = dec(line, steps);
    *p++ = '\n';
    *p = 0;
    emit("DZCOUNTS ");
    emit(line);
    encoder enc[2] = {{0, 0}, {0, 0}};
    DzMeasurementF32 m = {{0}, {0}, 0.0f, 0.0f, 0.0f};
    float believed = 0.0f;
    for (uint32_t k = 0; k < steps; k++) {
        size_t r = header + (size_t)k * RECORD;
        uint32_t regs = word(seq, r);
        float c1 = (float)encoder_read(&enc[0], (uint16_t)(regs & 0xffffu));
        float c3 = (float)encoder_read(&enc[1], (uint16_t)(regs >> 16));
        float v1, v3, x[4];
        if (version == 3) {
            if (ekf_estimate(&kalman, c1, c3, believed, x))
                return fail(emit, "the Kalman filter refused a period");
        } else {
            if (dz_f32_difference_update(&rate[0], c1, &v1) != DZ_STATUS_OK ||
                dz_f32_difference_update(&rate[1], c3, &v3) != DZ_STATUS_OK)
                return fail(emit, "dz_f32_difference_update failed");
            x[0] = QUANTUM * c1;
            x[1] = QUANTUM * v1;
            x[2] = QUANTUM * c3;
            x[3] = QUANTUM * v3;
        }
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
        /* The input believed applied: the deadzone of the width estimates (at least 0). */
        if (dz_f32_deadzone(dhat[0] > 0.0f ? dhat[0] : 0.0f, dhat[1] > 0.0f ? dhat[1] : 0.0f,
                            applied, &believed) != DZ_STATUS_OK)
            believed = 0.0f;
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
        if (k == steps / 2 && version == 2) {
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
