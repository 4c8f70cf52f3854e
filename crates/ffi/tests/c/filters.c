/* Runs every filter of gyroaid.h on the input the Rust test wrote and writes the outputs, for
 * tests/ffi/c.rs to compare with the Rust filters bit for bit. Also checks the init errors.
 *
 * usage: filters INPUT OUTPUT
 *   INPUT:  uint64 n, then n doubles of gyro (rad/s), then n doubles of alpha (rad/s^2), then
 *           the optimal filter's 4-state model (T, phi 16, q 16, h 8, r 4 doubles, row-major)
 *           and its gyro-only 3-state model (T, phi 9, q 9, h 3, r 1)
 *   OUTPUT: for each run in the order below, n doubles (float outputs widened exactly) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gyroaid.h"

#define T_S (1.0 / 800.0)
#define R 3.05e-6
#define Q 1.73e-3
#define BIAS_Q 1e-9
#define GAIN 0.0884

static int failures = 0;

static void check(int ok, const char *what) {
    if (!ok) {
        fprintf(stderr, "FAIL: %s\n", what);
        failures++;
    }
}

/* An init that must fail with `code` and a message starting with `name`. */
static void expect_error(int got, int code, const char *name, const char *what) {
    const char *m = gyroaid_error_message(got);
    if (got != code || strncmp(m, name, strlen(name)) != 0) {
        fprintf(stderr, "FAIL: %s: got %d (%s), want %d naming %s\n", what, got, m, code, name);
        failures++;
    }
}

static void put(FILE *f, double v) { check(fwrite(&v, sizeof v, 1, f) == 1, "write"); }

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s INPUT OUTPUT\n", argv[0]);
        return 2;
    }
    FILE *in = fopen(argv[1], "rb");
    if (!in) {
        perror(argv[1]);
        return 2;
    }
    unsigned long long n = 0;
    if (fread(&n, sizeof n, 1, in) != 1 || n == 0 || n > 10000000ULL) {
        fprintf(stderr, "%s: bad header\n", argv[1]);
        return 2;
    }
    double *gyro = malloc(n * sizeof *gyro), *alpha = malloc(n * sizeof *alpha);
    if (!gyro || !alpha || fread(gyro, sizeof *gyro, n, in) != n ||
        fread(alpha, sizeof *alpha, n, in) != n) {
        fprintf(stderr, "%s: short read\n", argv[1]);
        return 2;
    }
    /* The optimal filter's models, as a host design tool exports them. */
    double m4[1 + 16 + 16 + 8 + 4], m3[1 + 9 + 9 + 3 + 1];
    if (fread(m4, sizeof *m4, sizeof m4 / sizeof *m4, in) != sizeof m4 / sizeof *m4 ||
        fread(m3, sizeof *m3, sizeof m3 / sizeof *m3, in) != sizeof m3 / sizeof *m3) {
        fprintf(stderr, "%s: short read of the models\n", argv[1]);
        return 2;
    }
    const double *phi4 = m4 + 1, *q4 = m4 + 17, *h4 = m4 + 33, *r4 = m4 + 41;
    const double *phi3 = m3 + 1, *q3 = m3 + 10, *h3 = m3 + 19, *r3 = m3 + 22;
    fclose(in);
    FILE *out = fopen(argv[2], "wb");
    if (!out) {
        perror(argv[2]);
        return 2;
    }
    double x0 = gyro[0];
    float x0f = (float)gyro[0];
    unsigned long long i;

    /* Static storage for one, stack for the others: both are the caller's. */
    static gyroaid_kalman k;
    gyroaid_kalman_f32 kf;
    gyroaid_steady_kalman s, sg;
    gyroaid_steady_kalman_f32 sf;
    gyroaid_bias_kalman b;
    gyroaid_bias_kalman_f32 bf;
    gyroaid_butterworth bw;
    gyroaid_butterworth_f32 bwf;
    gyroaid_pt1 p;
    gyroaid_notch nt;
    gyroaid_notch_f32 ntf;
    gyroaid_pt1_f32 pf;
    static gyroaid_optimal o, os;
    static gyroaid_optimal_f32 of;
    static gyroaid_optimal_gyro og;
    static gyroaid_optimal_gyro_f32 ogf;

    check(gyroaid_kalman_init(&k, T_S, R, Q, x0) == GYROAID_OK, "kalman init");
    check(gyroaid_kalman_f32_init(&kf, T_S, R, Q, x0f) == GYROAID_OK, "kalman_f32 init");
    check(gyroaid_steady_kalman_init(&s, T_S, R, Q, x0) == GYROAID_OK, "steady init");
    check(gyroaid_steady_kalman_init_gain(&sg, T_S, GAIN, x0) == GYROAID_OK, "steady gain init");
    check(gyroaid_steady_kalman_f32_init(&sf, T_S, R, Q, x0f) == GYROAID_OK, "steady_f32 init");
    check(gyroaid_bias_kalman_init(&b, T_S, R, Q, BIAS_Q, x0) == GYROAID_OK, "bias init");
    check(gyroaid_bias_kalman_f32_init(&bf, T_S, R, Q, BIAS_Q, x0f) == GYROAID_OK, "bias_f32 init");
    check(gyroaid_butterworth_init(&bw, 2, 50.0, 800.0, x0) == GYROAID_OK, "butterworth init");
    check(gyroaid_butterworth_f32_init(&bwf, 4, 90.0, 800.0, x0f) == GYROAID_OK, "butterworth_f32 init");
    check(gyroaid_pt1_init(&p, 40.0, 800.0, x0) == GYROAID_OK, "pt1 init");
    check(gyroaid_pt1_f32_init(&pf, 40.0, 800.0, x0f) == GYROAID_OK, "pt1_f32 init");
    check(gyroaid_notch_init(&nt, 2.0, 1.5, 800.0, x0) == GYROAID_OK, "notch init");
    check(gyroaid_notch_f32_init(&ntf, 120.0, 30.0, 800.0, x0f) == GYROAID_OK, "notch_f32 init");
    check(gyroaid_optimal_init(&o, m4[0], phi4, q4, h4, r4, x0) == GYROAID_OK, "optimal init");
    check(gyroaid_optimal_init(&os, m4[0], phi4, q4, h4, r4, x0) == GYROAID_OK, "optimal init 2");
    check(gyroaid_optimal_f32_init(&of, m4[0], phi4, q4, h4, r4, x0f) == GYROAID_OK,
          "optimal_f32 init");
    check(gyroaid_optimal_gyro_init(&og, m3[0], phi3, q3, h3, r3, x0) == GYROAID_OK,
          "optimal_gyro init");
    check(gyroaid_optimal_gyro_f32_init(&ogf, m3[0], phi3, q3, h3, r3, x0f) == GYROAID_OK,
          "optimal_gyro_f32 init");

    for (i = 0; i < n; i++) put(out, gyroaid_kalman_step(&k, gyro[i], alpha[i]));
    for (i = 0; i < n; i++) put(out, gyroaid_kalman_f32_step(&kf, (float)gyro[i], (float)alpha[i]));
    for (i = 0; i < n; i++) put(out, gyroaid_steady_kalman_step(&s, gyro[i], alpha[i]));
    for (i = 0; i < n; i++) put(out, gyroaid_steady_kalman_step(&sg, gyro[i], alpha[i]));
    for (i = 0; i < n; i++) put(out, gyroaid_steady_kalman_f32_step(&sf, (float)gyro[i], (float)alpha[i]));
    for (i = 0; i < n; i++) put(out, gyroaid_bias_kalman_step(&b, gyro[i], alpha[i]));
    for (i = 0; i < n; i++) put(out, gyroaid_bias_kalman_f32_step(&bf, (float)gyro[i], (float)alpha[i]));
    for (i = 0; i < n; i++) put(out, gyroaid_butterworth_step(&bw, gyro[i]));
    for (i = 0; i < n; i++) put(out, gyroaid_butterworth_f32_step(&bwf, (float)gyro[i]));
    for (i = 0; i < n; i++) put(out, gyroaid_pt1_step(&p, gyro[i]));
    for (i = 0; i < n; i++) put(out, gyroaid_pt1_f32_step(&pf, (float)gyro[i]));
    for (i = 0; i < n; i++) put(out, gyroaid_notch_step(&nt, gyro[i]));
    for (i = 0; i < n; i++) put(out, gyroaid_notch_f32_step(&ntf, (float)gyro[i]));
    for (i = 0; i < n; i++) put(out, gyroaid_optimal_step(&o, gyro[i], alpha[i]));
    for (i = 0; i < n; i++) put(out, gyroaid_optimal_f32_step(&of, (float)gyro[i], (float)alpha[i]));
    for (i = 0; i < n; i++) put(out, gyroaid_optimal_gyro_step(&og, gyro[i]));
    {
        /* The block forms, in place: two blocks, so the state carries over between them. */
        double *buf = malloc(n * sizeof *buf);
        float *g32 = malloc(n * sizeof *g32);
        check(buf && g32, "malloc");
        memcpy(buf, gyro, n * sizeof *buf);
        for (i = 0; i < n; i++) g32[i] = (float)gyro[i];
        check(gyroaid_optimal_step_slice(&os, buf, alpha, buf, n / 3) == GYROAID_OK, "slice 1");
        check(gyroaid_optimal_step_slice(&os, buf + n / 3, alpha + n / 3, buf + n / 3, n - n / 3) ==
                  GYROAID_OK,
              "slice 2");
        check(gyroaid_optimal_gyro_f32_step_slice(&ogf, g32, g32, n) == GYROAID_OK, "gyro slice");
        for (i = 0; i < n; i++) put(out, buf[i]);
        for (i = 0; i < n; i++) put(out, g32[i]);
        free(buf);
        free(g32);
    }
    /* The bias estimate after the run, and a reset run of the f64 Kalman filter. */
    put(out, gyroaid_bias_kalman_bias_rad_s2(&b));
    put(out, gyroaid_bias_kalman_f32_bias_rad_s2(&bf));
    check(gyroaid_kalman_reset(&k, x0) == GYROAID_OK, "kalman reset");
    for (i = 0; i < n; i++) put(out, gyroaid_kalman_step(&k, gyro[i], alpha[i]));
    /* The optimal filters' gains and crossovers. */
    put(out, gyroaid_optimal_steady_gain(&o));
    put(out, gyroaid_optimal_crossover_hz(&o));
    put(out, gyroaid_optimal_f32_steady_gain(&of));
    put(out, gyroaid_optimal_f32_crossover_hz(&of));
    put(out, gyroaid_optimal_gyro_steady_gain(&og));
    check(isnan(gyroaid_optimal_gyro_crossover_hz(&og)), "gyro-only crossover is NaN");
    check(fclose(out) == 0, "close output");

    /* Bad parameters: the code names the parameter, and the struct is left unusable. */
    gyroaid_kalman bad;
    expect_error(gyroaid_kalman_init(&bad, -1.0, R, Q, 0.0), GYROAID_ERR_SAMPLE_PERIOD_S,
                 "sample_period_s", "negative period");
    check(isnan(gyroaid_kalman_step(&bad, 1.0, 0.0)), "step after a failed init is NaN");
    check(gyroaid_kalman_reset(&bad, 0.0) == GYROAID_ERR_NOT_INITIALIZED, "reset after failed init");
    expect_error(gyroaid_kalman_init(&bad, T_S, 0.0, Q, 0.0), GYROAID_ERR_R, "r (", "zero r");
    expect_error(gyroaid_kalman_init(&bad, T_S, R, -1.0, 0.0), GYROAID_ERR_Q, "q (", "negative q");
    expect_error(gyroaid_kalman_init(&bad, T_S, R, NAN, 0.0), GYROAID_ERR_Q, "q (", "NaN q");
    expect_error(gyroaid_kalman_init(&bad, T_S, R, Q, INFINITY), GYROAID_ERR_X0, "x0", "infinite x0");
    expect_error(gyroaid_kalman_init(NULL, T_S, R, Q, 0.0), GYROAID_ERR_NULL, "the filter pointer",
                 "NULL");
    check(isnan(gyroaid_kalman_step(NULL, 1.0, 0.0)), "step on NULL is NaN");
    expect_error(gyroaid_kalman_f32_init(&kf, T_S, 1e30, Q, 0.0f), GYROAID_ERR_R, "r (",
                 "r beyond float");
    expect_error(gyroaid_steady_kalman_init_gain(&sg, T_S, 1.5, 0.0), GYROAID_ERR_K, "k (",
                 "gain above 1");
    expect_error(gyroaid_bias_kalman_init(&b, T_S, R, Q, 0.0, 0.0), GYROAID_ERR_BIAS_Q_PER_STEP,
                 "bias_q_per_step", "zero bias q");
    expect_error(gyroaid_butterworth_init(&bw, 9, 50.0, 800.0, 0.0), GYROAID_ERR_ORDER, "order",
                 "order 9");
    expect_error(gyroaid_butterworth_init(&bw, 0, 50.0, 800.0, 0.0), GYROAID_ERR_ORDER, "order",
                 "order 0");
    expect_error(gyroaid_butterworth_init(&bw, 2, 400.0, 800.0, 0.0), GYROAID_ERR_CUTOFF_HZ,
                 "cutoff_hz", "cutoff at Nyquist");
    expect_error(gyroaid_butterworth_f32_init(&bwf, 2, 50.0, NAN, 0.0f), GYROAID_ERR_RATE_HZ,
                 "rate_hz", "NaN rate");
    expect_error(gyroaid_pt1_init(&p, -5.0, 800.0, 0.0), GYROAID_ERR_CUTOFF_HZ, "cutoff_hz",
                 "negative cutoff");
    expect_error(gyroaid_pt1_f32_init(&pf, 5.0, 0.0, 0.0f), GYROAID_ERR_RATE_HZ, "rate_hz",
                 "zero rate");
    expect_error(gyroaid_notch_init(&nt, 400.0, 10.0, 800.0, 0.0), GYROAID_ERR_CENTRE_HZ,
                 "centre_hz", "notch centre at Nyquist");
    check(isnan(gyroaid_notch_step(&nt, 1.0)), "notch step after a failed init is NaN");
    expect_error(gyroaid_notch_init(&nt, 100.0, 0.0, 800.0, 0.0), GYROAID_ERR_BANDWIDTH_HZ,
                 "bandwidth_hz", "zero notch bandwidth");
    expect_error(gyroaid_notch_f32_init(&ntf, 100.0, 10.0, -800.0, 0.0f), GYROAID_ERR_RATE_HZ,
                 "rate_hz", "negative notch rate");
    /* The optimal filter: each matrix named when NULL or wrong. */
    gyroaid_optimal ob;
    double bad4[16];
    expect_error(gyroaid_optimal_init(&ob, m4[0], NULL, q4, h4, r4, 0.0), GYROAID_ERR_PHI, "phi (",
                 "NULL phi");
    check(isnan(gyroaid_optimal_step(&ob, 1.0, 0.0)), "optimal step after a failed init is NaN");
    check(gyroaid_optimal_step_slice(&ob, gyro, alpha, NULL, 0) == GYROAID_ERR_NOT_INITIALIZED,
          "optimal slice after a failed init");
    check(isnan(gyroaid_optimal_steady_gain(&ob)), "gain after a failed init is NaN");
    expect_error(gyroaid_optimal_init(&ob, m4[0], phi4, NULL, h4, r4, 0.0), GYROAID_ERR_Q_PROCESS,
                 "q_process", "NULL q");
    expect_error(gyroaid_optimal_init(&ob, m4[0], phi4, q4, NULL, r4, 0.0), GYROAID_ERR_H, "h (",
                 "NULL h");
    expect_error(gyroaid_optimal_init(&ob, m4[0], phi4, q4, h4, NULL, 0.0),
                 GYROAID_ERR_R_MEASUREMENT, "r_measurement", "NULL r");
    memcpy(bad4, phi4, sizeof bad4);
    bad4[5] = NAN;
    expect_error(gyroaid_optimal_init(&ob, m4[0], bad4, q4, h4, r4, 0.0), GYROAID_ERR_PHI, "phi (",
                 "NaN in phi");
    memcpy(bad4, q4, sizeof bad4);
    bad4[1] += 1.0; /* no longer symmetric */
    expect_error(gyroaid_optimal_init(&ob, m4[0], phi4, bad4, h4, r4, 0.0), GYROAID_ERR_Q_PROCESS,
                 "q_process", "asymmetric q");
    {
        const double r_bad[4] = {-1.0, 0.0, 0.0, 1.0};
        expect_error(gyroaid_optimal_init(&ob, m4[0], phi4, q4, h4, r_bad, 0.0),
                     GYROAID_ERR_R_MEASUREMENT, "r_measurement", "negative r");
    }
    expect_error(gyroaid_optimal_init(&ob, 0.0, phi4, q4, h4, r4, 0.0), GYROAID_ERR_SAMPLE_PERIOD_S,
                 "sample_period_s", "zero period");
    expect_error(gyroaid_optimal_init(&ob, m4[0], phi4, q4, h4, r4, NAN), GYROAID_ERR_X0, "x0",
                 "NaN x0");
    {
        /* An unstable mode no measurement sees: no stable steady filter. */
        double phi_u[16] = {0}, h_z[8] = {0};
        phi_u[0] = 2.0;
        phi_u[5] = phi_u[10] = phi_u[15] = 0.5;
        h_z[1] = 1.0;
        h_z[6] = 1.0;
        expect_error(gyroaid_optimal_init(&ob, m4[0], phi_u, q4, h_z, r4, 0.0),
                     GYROAID_ERR_NO_CONVERGENCE, "the steady-state Riccati", "undetectable model");
    }
    check(gyroaid_optimal_step_slice(&o, NULL, alpha, NULL, 5) == GYROAID_ERR_NULL, "slice NULL");
    check(gyroaid_optimal_step_slice(&o, NULL, NULL, NULL, 0) == GYROAID_OK, "empty slice");
    check(sizeof(gyroaid_optimal) == 8 * (GYROAID_OPTIMAL_WORDS + 1), "optimal struct size");
    check(strcmp(gyroaid_error_message(12345), "unknown gyroaid error code") == 0, "unknown code");
    check(sizeof(gyroaid_kalman) == 8 * (GYROAID_KALMAN_WORDS + 1), "struct size");

    free(gyro);
    free(alpha);
    if (failures) {
        fprintf(stderr, "%d failures\n", failures);
        return 1;
    }
    printf("ok\n");
    return 0;
}
