/* Timing of ispkit_controller_step called from C: the paper platform's
 * PA-MRAC controller over the inputs in INPUTS (8 doubles a period, written
 * by benches/step.rs), REPEATS passes, median ns per step on stdout.
 *
 *   bench SCENARIO INPUTS REPEATS */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include "ispkit.h"

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static ispkit_controller controller;

static int compare(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv) {
    ispkit_controller_params p;
    char err[512];
    FILE *f;
    long n, r, repeats, k;
    ispkit_inputs *in;
    double *ns, sink = 0.0;
    if (argc != 4) {
        return 2;
    }
    repeats = atol(argv[3]);
    if (ispkit_controller_params_from_scenario(argv[1], &p, err, sizeof err) != ISPKIT_OK) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    p.mode = ISPKIT_MODE_MRAC;
    if (ispkit_controller_init(&controller, &p, p.ts_s, err, sizeof err) != ISPKIT_OK) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    f = fopen(argv[2], "rb");
    if (!f) {
        return 1;
    }
    fseek(f, 0, SEEK_END);
    n = ftell(f) / (long)(8 * sizeof(double));
    fseek(f, 0, SEEK_SET);
    in = (ispkit_inputs *)malloc((size_t)n * sizeof *in);
    ns = (double *)malloc((size_t)repeats * sizeof *ns);
    for (k = 0; k < n; k++) {
        double row[8];
        if (fread(row, sizeof row, 1, f) != 1) {
            return 1;
        }
        in[k].w1 = row[0];
        in[k].w2 = row[1];
        in[k].theta2 = row[2];
        in[k].theta_e = row[3];
        in[k].theta_E = row[4];
        in[k].w2a = row[5];
        in[k].w_obs = row[6];
        in[k].flags = (uint32_t)row[7];
    }
    fclose(f);
    for (r = 0; r < repeats; r++) {
        struct timespec t0, t1;
        ispkit_controller_reset(&controller);
        clock_gettime(CLOCK_MONOTONIC, &t0);
        for (k = 0; k < n; k++) {
            ispkit_outputs o;
            ispkit_controller_step(&controller, &in[k], &o);
            sink += o.v;
        }
        clock_gettime(CLOCK_MONOTONIC, &t1);
        ns[r] = ((double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec)) / (double)n;
    }
    qsort(ns, (size_t)repeats, sizeof *ns, compare);
    printf("%.3f %g\n", ns[repeats / 2], sink);
    free(in);
    free(ns);
    return 0;
}
