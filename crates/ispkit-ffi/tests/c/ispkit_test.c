/* The C side of ispkit-ffi's tests, written against include/ispkit.h alone.
 *
 *   ispkit_test replay SCENARIO LOG OUT   the controller over a recorded log,
 *                                         as `ispkit replay controller` runs it
 *   ispkit_test errors OUT                every error path: NULL pointers are
 *                                         checked here, each invalid field's
 *                                         code and message is written to OUT
 *   ispkit_test loop OUT                  a closed loop of its own through the
 *                                         blocks one by one
 *
 * Numbers are written as the hexadecimal bits of the doubles, so that the
 * Rust side compares them bit for bit. Exit code 0 on success. */
#include "ispkit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;

#define CHECK(cond)                                                       \
    do {                                                                  \
        if (!(cond)) {                                                    \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__,        \
                    __LINE__, #cond);                                     \
            failures++;                                                   \
        }                                                                 \
    } while (0)

static unsigned long long bits(double x) {
    unsigned long long u;
    memcpy(&u, &x, sizeof u);
    return u;
}

/* ------------------------------------------------------------------------ */
/* A CSV log: a header line of names, then rows of numbers. */

#define MAX_COLUMNS 128

typedef struct {
    char *names[MAX_COLUMNS];
    size_t columns;
    size_t rows;
    double *values; /* rows x columns */
} table;

static int read_table(const char *path, table *t) {
    FILE *f = fopen(path, "r");
    static char line[1 << 16];
    size_t cap = 0;
    memset(t, 0, sizeof *t);
    if (!f) {
        fprintf(stderr, "cannot open %s\n", path);
        return -1;
    }
    if (!fgets(line, sizeof line, f)) {
        fclose(f);
        return -1;
    }
    {
        char *tok = strtok(line, ",\r\n");
        while (tok && t->columns < MAX_COLUMNS) {
            size_t n = strlen(tok) + 1;
            t->names[t->columns] = (char *)malloc(n);
            memcpy(t->names[t->columns], tok, n);
            t->columns++;
            tok = strtok(NULL, ",\r\n");
        }
    }
    while (fgets(line, sizeof line, f)) {
        char *p = line;
        size_t j;
        if (line[0] == '\n' || line[0] == '\0') {
            continue;
        }
        if (t->rows == cap) {
            cap = cap ? 2 * cap : 1024;
            t->values = (double *)realloc(t->values, cap * t->columns * sizeof(double));
        }
        for (j = 0; j < t->columns; j++) {
            char *end;
            t->values[t->rows * t->columns + j] = strtod(p, &end);
            p = (*end == ',') ? end + 1 : end;
        }
        t->rows++;
    }
    fclose(f);
    return 0;
}

static long column(const table *t, const char *name) {
    size_t j;
    for (j = 0; j < t->columns; j++) {
        if (strcmp(t->names[j], name) == 0) {
            return (long)j;
        }
    }
    return -1;
}

static double at(const table *t, long j, size_t k) {
    return j < 0 ? 0.0 : t->values[k * t->columns + (size_t)j];
}

static void free_table(table *t) {
    size_t j;
    for (j = 0; j < t->columns; j++) {
        free(t->names[j]);
    }
    free(t->values);
}

/* ------------------------------------------------------------------------ */
/* replay: the controller over a log, with the column mapping of
 * `ispkit replay controller`. */

static ispkit_controller controller; /* static storage: no heap */

static int replay(const char *scenario, const char *log, const char *out_path) {
    ispkit_controller_params p;
    char err[512];
    table t;
    int run_log, mrac;
    long c_w1, c_w2, c_theta2, c_te = -1, c_tbe = -1, c_w2a = -1, c_wobs;
    size_t k;
    FILE *out;
    int32_t rc = ispkit_controller_params_from_scenario(scenario, &p, err, sizeof err);
    if (rc != ISPKIT_OK) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    rc = ispkit_controller_init(&controller, &p, p.ts_s, err, sizeof err);
    if (rc != ISPKIT_OK) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    if (read_table(log, &t) != 0) {
        return 1;
    }
    mrac = p.mode == ISPKIT_MODE_MRAC;
    /* A run's recorded signals replay as they are: what the controller
     * measured and the observer's output it used. */
    run_log = column(&t, "w1_gyro") >= 0 && column(&t, "w2_hat") >= 0;
    c_w1 = column(&t, run_log ? "w1_gyro" : "w1");
    c_w2 = column(&t, run_log ? "w2_hat" : "w2");
    c_theta2 = column(&t, "theta2");
    if (mrac && run_log) {
        c_w2a = column(&t, "w2a_hat");
    } else if (mrac) {
        c_te = column(&t, "theta_e");
        c_tbe = column(&t, "theta_E");
        c_w2a = column(&t, "w2A");
    }
    c_wobs = column(&t, "w_obs");
    if (c_w1 < 0 || c_w2 < 0 || c_theta2 < 0 || (mrac && c_w2a < 0) ||
        (run_log && c_wobs < 0)) {
        fprintf(stderr, "%s: a column is missing\n", log);
        free_table(&t);
        return 1;
    }
    out = fopen(out_path, "w");
    if (!out) {
        free_table(&t);
        return 1;
    }
    for (k = 0; k < t.rows; k++) {
        ispkit_inputs in;
        ispkit_outputs o;
        in.w1 = at(&t, c_w1, k);
        in.w2 = at(&t, c_w2, k);
        in.theta2 = at(&t, c_theta2, k);
        in.theta_e = at(&t, c_te, k);
        in.theta_E = at(&t, c_tbe, k);
        in.w2a = at(&t, c_w2a, k);
        in.w_obs = at(&t, c_wobs, k);
        in.flags = c_wobs >= 0 ? ISPKIT_INPUT_W_OBS : 0u;
        ispkit_controller_step(&controller, &in, &o);
        fprintf(out, "%016llx %016llx %016llx %016llx %016llx %016llx %u %u\n",
                bits(o.v), bits(o.u), bits(o.ff), bits(o.w_obs), bits(o.s0),
                bits(o.fallback_weight), (unsigned)o.fallback, (unsigned)o.status);
    }
    fclose(out);
    free_table(&t);
    return 0;
}

/* ------------------------------------------------------------------------ */
/* The blocks one by one, each with its settings: what the error paths and
 * the closed loop below drive. */

typedef struct {
    ispkit_pi pi;
    ispkit_notch notch;
    ispkit_nffcs nffcs;
    ispkit_mrac mrac;
    ispkit_observer observer;
    ispkit_isolation meter;
    ispkit_pi_params pp;
    ispkit_notch_params np;
    ispkit_nffcs_params fp;
    ispkit_compensator_params cp;
    ispkit_mrac_params mp;
    ispkit_law_params lp;
    ispkit_observer_params op;
    ispkit_isolation_params ip;
} blocks;

/* Every block's default settings, the adaptive law's those of the
 * projection algorithm; the blocks themselves are left as they are. */
static void blocks_defaults(blocks *b) {
    CHECK(ispkit_pi_params_default(&b->pp) == ISPKIT_OK);
    CHECK(ispkit_notch_params_default(&b->np) == ISPKIT_OK);
    CHECK(ispkit_nffcs_params_default(&b->fp) == ISPKIT_OK);
    CHECK(ispkit_compensator_params_default(&b->cp) == ISPKIT_OK);
    CHECK(ispkit_mrac_params_default(&b->mp) == ISPKIT_OK);
    CHECK(ispkit_law_params_default(&b->lp, ISPKIT_LAW_PROJECTION) == ISPKIT_OK);
    CHECK(ispkit_observer_params_default(&b->op) == ISPKIT_OK);
    CHECK(ispkit_isolation_params_default(&b->ip) == ISPKIT_OK);
}

/* ------------------------------------------------------------------------ */
/* errors */

static FILE *cases;

/* Initializes a controller from `p` and records the code and message. */
static void controller_case(const char *name, const ispkit_controller_params *p, double ts) {
    char err[1024];
    int32_t rc = ispkit_controller_init(&controller, p, ts, err, sizeof err);
    CHECK(rc < 0);
    fprintf(cases, "%s\t%d\t%s\n", name, (int)rc, err);
}

static ispkit_controller_params defaults(void) {
    ispkit_controller_params p;
    CHECK(ispkit_controller_params_default(&p) == ISPKIT_OK);
    return p;
}

#define CASE(name, statement)                                             \
    do {                                                                  \
        ispkit_controller_params p = defaults();                          \
        statement;                                                        \
        controller_case(name, &p, 1e-3);                                  \
    } while (0)

static void block_case(const char *name, int32_t rc, const char *err) {
    CHECK(rc < 0);
    fprintf(cases, "%s\t%d\t%s\n", name, (int)rc, err);
}

static void null_pointers(void) {
    static ispkit_controller zeroed; /* never initialized */
    ispkit_controller_params p = defaults();
    ispkit_inputs in;
    ispkit_outputs out;
    char err[1024];
    memset(&in, 0, sizeof in);

    CHECK(ispkit_controller_params_default(NULL) == ISPKIT_ERR_NULL);
    CHECK(ispkit_controller_init(NULL, &p, 1e-3, err, sizeof err) == ISPKIT_ERR_NULL);
    CHECK(strcmp(err, "`c` is a NULL pointer") == 0);
    CHECK(ispkit_controller_init(&controller, NULL, 1e-3, err, sizeof err) == ISPKIT_ERR_NULL);
    CHECK(strcmp(err, "`p` is a NULL pointer") == 0);
    /* A NULL err is allowed; so is a length of 0. */
    CHECK(ispkit_controller_init(&controller, NULL, 1e-3, NULL, 100) == ISPKIT_ERR_NULL);
    err[0] = 'x';
    CHECK(ispkit_controller_init(&controller, NULL, 1e-3, err, 0) == ISPKIT_ERR_NULL);
    CHECK(err[0] == 'x');
    /* A short buffer gets the start of the message, NUL-terminated. */
    CHECK(ispkit_controller_init(&controller, NULL, 1e-3, err, 5) == ISPKIT_ERR_NULL);
    CHECK(strcmp(err, "`p` ") == 0);
    CHECK(ispkit_controller_init(&controller, NULL, 1e-3, err, 1) == ISPKIT_ERR_NULL);
    CHECK(err[0] == '\0');

    /* Success clears the message. */
    strcpy(err, "stale");
    CHECK(ispkit_controller_init(&controller, &p, 1e-3, err, sizeof err) == ISPKIT_OK);
    CHECK(err[0] == '\0');
    ispkit_controller_step(&controller, &in, &out);
    CHECK((out.status & ISPKIT_STATUS_NOT_RUN) == 0);

    /* NULL or uninitialized storage runs nothing and says so. */
    out.v = 1.0;
    ispkit_controller_step(NULL, &in, &out);
    CHECK(out.status == ISPKIT_STATUS_NOT_RUN && out.v == 0.0 && out.u == 0.0);
    out.v = 1.0;
    ispkit_controller_step(&zeroed, &in, &out);
    CHECK(out.status == ISPKIT_STATUS_NOT_RUN && out.v == 0.0);
    ispkit_controller_step(&controller, NULL, &out);
    CHECK(out.status == ISPKIT_STATUS_NOT_RUN);
    ispkit_controller_step(&controller, &in, NULL); /* nothing to write: no-op */
    ispkit_controller_reset(NULL);
    ispkit_controller_reset(&zeroed);
    ispkit_controller_step(&zeroed, &in, &out);
    CHECK(out.status == ISPKIT_STATUS_NOT_RUN);

    /* A failed init leaves the storage uninitialized, even a good one. */
    p.pi.kp = -1.0;
    CHECK(ispkit_controller_init(&controller, &p, 1e-3, err, sizeof err) == ISPKIT_ERR_OUT_OF_RANGE);
    ispkit_controller_step(&controller, &in, &out);
    CHECK(out.status == ISPKIT_STATUS_NOT_RUN);

    CHECK(ispkit_controller_params_from_scenario(NULL, &p, err, sizeof err) == ISPKIT_ERR_NULL);
    CHECK(strcmp(err, "`scenario_path` is a NULL pointer") == 0);
    CHECK(ispkit_controller_params_from_scenario("x.toml", NULL, err, sizeof err) == ISPKIT_ERR_NULL);
    CHECK(ispkit_controller_params_from_scenario("/nonexistent/ispkit.toml", &p, err, sizeof err) ==
          ISPKIT_ERR_SCENARIO);
    CHECK(strstr(err, "/nonexistent/ispkit.toml") != NULL);

    /* Status names. */
    CHECK(strcmp(ispkit_status_name(0), "ok") == 0);
    CHECK(strcmp(ispkit_status_name(ISPKIT_STATUS_SATURATED), "saturated") == 0);
    CHECK(strcmp(ispkit_status_name(ISPKIT_STATUS_NOT_RUN), "not_run") == 0);
    CHECK(strcmp(ispkit_status_name(3), "unknown") == 0);

    /* Every block: NULL defaults, NULL storage or parameters, uninitialized
     * storage. */
    {
        static blocks b; /* static storage: no heap, the blocks uninitialized */
        ispkit_observer_input oi;
        ispkit_isolation_report report;
        uint32_t s = 0;
        memset(&oi, 0, sizeof oi);
        CHECK(ispkit_pi_params_default(NULL) == ISPKIT_ERR_NULL);
        CHECK(ispkit_notch_params_default(NULL) == ISPKIT_ERR_NULL);
        CHECK(ispkit_nffcs_params_default(NULL) == ISPKIT_ERR_NULL);
        CHECK(ispkit_compensator_params_default(NULL) == ISPKIT_ERR_NULL);
        CHECK(ispkit_mrac_params_default(NULL) == ISPKIT_ERR_NULL);
        CHECK(ispkit_law_params_default(NULL, ISPKIT_LAW_RLS) == ISPKIT_ERR_NULL);
        CHECK(ispkit_law_params_default(&b.lp, 7) == ISPKIT_ERR_INVALID_CHOICE);
        CHECK(ispkit_observer_params_default(NULL) == ISPKIT_ERR_NULL);
        CHECK(ispkit_isolation_params_default(NULL) == ISPKIT_ERR_NULL);
        blocks_defaults(&b);

        CHECK(ispkit_pi_init(NULL, &b.pp, 1e-3, err, sizeof err) == ISPKIT_ERR_NULL);
        CHECK(ispkit_pi_init(&b.pi, NULL, 1e-3, err, sizeof err) == ISPKIT_ERR_NULL);
        CHECK(ispkit_notch_init(NULL, &b.np, 1e-3, err, sizeof err) == ISPKIT_ERR_NULL);
        CHECK(ispkit_notch_init(&b.notch, NULL, 1e-3, err, sizeof err) == ISPKIT_ERR_NULL);
        CHECK(ispkit_nffcs_init(NULL, &b.fp, &b.cp, 1e-3, err, sizeof err) == ISPKIT_ERR_NULL);
        CHECK(ispkit_nffcs_init(&b.nffcs, NULL, &b.cp, 1e-3, err, sizeof err) == ISPKIT_ERR_NULL);
        CHECK(ispkit_nffcs_init(&b.nffcs, &b.fp, NULL, 1e-3, err, sizeof err) == ISPKIT_ERR_NULL);
        CHECK(strcmp(err, "`model` is a NULL pointer") == 0);
        CHECK(ispkit_mrac_init(NULL, &b.mp, &b.lp, err, sizeof err) == ISPKIT_ERR_NULL);
        CHECK(ispkit_mrac_init(&b.mrac, NULL, &b.lp, err, sizeof err) == ISPKIT_ERR_NULL);
        CHECK(ispkit_mrac_init(&b.mrac, &b.mp, NULL, err, sizeof err) == ISPKIT_ERR_NULL);
        CHECK(strcmp(err, "`law` is a NULL pointer") == 0);
        CHECK(ispkit_observer_init(NULL, &b.op, 1e-3, err, sizeof err) == ISPKIT_ERR_NULL);
        CHECK(ispkit_observer_init(&b.observer, NULL, 1e-3, err, sizeof err) == ISPKIT_ERR_NULL);
        CHECK(ispkit_isolation_init(NULL, &b.ip, err, sizeof err) == ISPKIT_ERR_NULL);
        CHECK(ispkit_isolation_init(&b.meter, NULL, err, sizeof err) == ISPKIT_ERR_NULL);

        /* Uninitialized storage (the failed inits above left it so). */
        CHECK(ispkit_pi_update(&b.pi, 1.0, 0.0, &s) == 0.0 && s == ISPKIT_STATUS_NOT_RUN);
        CHECK(ispkit_pi_update(NULL, 1.0, 0.0, NULL) == 0.0);
        CHECK(ispkit_notch_update(&b.notch, 1.0, &s) == 0.0 && s == ISPKIT_STATUS_NOT_RUN);
        CHECK(ispkit_nffcs_update(&b.nffcs, 1.0, 0.0, &s) == 0.0 && s == ISPKIT_STATUS_NOT_RUN);
        CHECK(ispkit_mrac_update(&b.mrac, 1.0, 0.0, &s) == 0.0 && s == ISPKIT_STATUS_NOT_RUN);
        CHECK(isnan(ispkit_mrac_s0(&b.mrac)) && isnan(ispkit_mrac_gain(NULL)));
        CHECK(ispkit_observer_update(&b.observer, &oi, &s) == 0.0 && s == ISPKIT_STATUS_NOT_RUN);
        ispkit_isolation_update(&b.meter, 1.0, 1.0, &s);
        CHECK(s == ISPKIT_STATUS_NOT_RUN);
        CHECK(ispkit_isolation_result(&b.meter, &report) == ISPKIT_ERR_NULL);
        ispkit_pi_reset(NULL);
        ispkit_notch_reset(&b.notch);
        ispkit_nffcs_reset(NULL);
        ispkit_mrac_reset(&b.mrac);
        ispkit_observer_reset(NULL);
        ispkit_isolation_reset(&b.meter);

        /* Initialized: NULL inputs of the observer, a meter without result. */
        CHECK(ispkit_observer_init(&b.observer, &b.op, 1e-3, err, sizeof err) == ISPKIT_OK);
        CHECK(ispkit_observer_update(&b.observer, NULL, &s) == 0.0 && s == ISPKIT_STATUS_NOT_RUN);
        CHECK(ispkit_isolation_init(&b.meter, &b.ip, err, sizeof err) == ISPKIT_OK);
        CHECK(ispkit_isolation_result(&b.meter, NULL) == ISPKIT_ERR_NULL);
        CHECK(ispkit_isolation_result(&b.meter, &report) == ISPKIT_ERR_NO_RESULT);
        CHECK(isnan(report.phi) && report.samples == 0);
        ispkit_isolation_update(&b.meter, 0.5, 0.0, &s); /* |w|_max = 0: no ratio */
        CHECK(ispkit_isolation_result(&b.meter, &report) == ISPKIT_ERR_NO_RESULT);
        CHECK(report.samples == 1 && report.max_w1 == 0.5);
        ispkit_isolation_update(&b.meter, NAN, 1.0, &s);
        CHECK(s == ISPKIT_STATUS_NON_FINITE_INPUT);
        ispkit_isolation_update(&b.meter, -0.25, 2.0, &s);
        CHECK(ispkit_isolation_result(&b.meter, &report) == ISPKIT_OK);
        CHECK(report.phi == 0.25 && report.rejected == 1 && report.samples == 2);

        /* Each block's invalid fields: code and message to the Rust side. */
        b.pp.kp = -1.0;
        block_case("block_pi_kp", ispkit_pi_init(&b.pi, &b.pp, 1e-3, err, sizeof err), err);
        b.pp.kp = 0.5;
        b.pp.anti_windup = 9;
        block_case("block_pi_anti_windup", ispkit_pi_init(&b.pi, &b.pp, 1e-3, err, sizeof err), err);
        b.pp.anti_windup = ISPKIT_ANTI_WINDUP_NONE;
        block_case("block_pi_ts", ispkit_pi_init(&b.pi, &b.pp, -1e-3, err, sizeof err), err);
        b.np.depth_db = 130.0;
        block_case("block_notch_depth_db", ispkit_notch_init(&b.notch, &b.np, 1e-3, err, sizeof err), err);
        b.fp.gamma = 0.0;
        block_case("block_nffcs_gamma", ispkit_nffcs_init(&b.nffcs, &b.fp, &b.cp, 1e-3, err, sizeof err), err);
        b.fp.gamma = 0.9;
        b.cp.neg_left.static_friction = NAN;
        block_case("block_nffcs_model", ispkit_nffcs_init(&b.nffcs, &b.fp, &b.cp, 1e-3, err, sizeof err), err);
        b.mp.b0 = 1e-9;
        block_case("block_mrac_b0", ispkit_mrac_init(&b.mrac, &b.mp, &b.lp, err, sizeof err), err);
        b.mp.b0 = 1.0;
        CHECK(ispkit_law_params_default(&b.lp, ISPKIT_LAW_RLS) == ISPKIT_OK);
        b.lp.p0 = 0.0;
        block_case("block_mrac_rls_p0", ispkit_mrac_init(&b.mrac, &b.mp, &b.lp, err, sizeof err), err);
        b.lp.kind = 2;
        block_case("block_mrac_law_kind", ispkit_mrac_init(&b.mrac, &b.mp, &b.lp, err, sizeof err), err);
        b.op.w2a_filter.kind = ISPKIT_SMOOTHING_TIME_CONSTANT;
        b.op.w2a_filter.value = 0.0;
        block_case("block_observer_w2a_filter", ispkit_observer_init(&b.observer, &b.op, 1e-3, err, sizeof err), err);
        b.ip.length = 0;
        block_case("block_isolation_length", ispkit_isolation_init(&b.meter, &b.ip, err, sizeof err), err);
    }
}

static int errors(const char *out_path) {
    cases = fopen(out_path, "w");
    if (!cases) {
        return 1;
    }
    null_pointers();
    CASE("pi_kp", p.pi.kp = -1.0);
    CASE("pi_ki", p.pi.ki = NAN);
    CASE("pi_v_max", p.pi.v_max = p.pi.v_min);
    CASE("pi_tracking_time", (p.pi.anti_windup = ISPKIT_ANTI_WINDUP_BACK_CALCULATION, p.pi.tracking_time = 0.0));
    CASE("pi_anti_windup", p.pi.anti_windup = 5);
    CASE("notch_center_hz", (p.notch_enabled = 1, p.notch.center_hz = 600.0, p.notch.width_hz = 60.0, p.notch.depth_db = 20.0));
    CASE("notch_width_hz", (p.notch_enabled = 1, p.notch.center_hz = 180.0, p.notch.width_hz = 400.0, p.notch.depth_db = 20.0));
    CASE("notch_depth_db", (p.notch_enabled = 1, p.notch.center_hz = 180.0, p.notch.width_hz = 60.0, p.notch.depth_db = 130.0));
    CASE("nffcs_gamma", p.nffcs.gamma = 1.5);
    CASE("nffcs_ke", p.nffcs.ke = 0.0);
    CASE("nffcs_alpha", (p.nffcs.smoothing.kind = ISPKIT_SMOOTHING_ALPHA, p.nffcs.smoothing.value = 0.0));
    CASE("nffcs_cutoff_hz", (p.nffcs.smoothing.kind = ISPKIT_SMOOTHING_CUTOFF_HZ, p.nffcs.smoothing.value = -5.0));
    CASE("nffcs_time_constant", (p.nffcs.smoothing.kind = ISPKIT_SMOOTHING_TIME_CONSTANT, p.nffcs.smoothing.value = NAN));
    CASE("nffcs_smoothing_kind", p.nffcs.smoothing.kind = 9);
    CASE("mrac_b0", p.mrac.b0 = 0.0);
    CASE("mrac_u_bound", p.mrac.u_bound = -1.0);
    CASE("law_kind", p.law.kind = 3);
    CASE("pa_lambda", (p.law.kind = ISPKIT_LAW_PROJECTION, p.law.lambda = 1.5));
    CASE("pa_rho0", (p.law.kind = ISPKIT_LAW_PROJECTION, p.law.rho0 = 0.0));
    CASE("pa_rho_min", (p.law.kind = ISPKIT_LAW_PROJECTION, p.law.safeguards.pure_law = 0, p.law.safeguards.rho_min = -1.0));
    CASE("pa_rho0_below_rho_min", (p.law.kind = ISPKIT_LAW_PROJECTION, p.law.safeguards.pure_law = 0, p.law.safeguards.rho_min = 2.0));
    CASE("rls_lambda", (p.law.kind = ISPKIT_LAW_RLS, p.law.lambda = 0.0));
    CASE("rls_p0", (p.law.kind = ISPKIT_LAW_RLS, p.law.p0 = -1.0));
    CASE("rls_p_max", (p.law.kind = ISPKIT_LAW_RLS, p.law.safeguards.pure_law = 0, p.law.safeguards.p_max = -1.0));
    CASE("rls_p0_above_p_max", (p.law.kind = ISPKIT_LAW_RLS, p.law.safeguards.pure_law = 0, p.law.safeguards.p_max = 10.0));
    CASE("rls_s0_init", (p.law.kind = ISPKIT_LAW_RLS, p.law.safeguards.pure_law = 0, p.law.safeguards.s0_min = -1.0, p.law.safeguards.s0_max = 1.0, p.law.s0_init = 2.0));
    CASE("rls_s0_bounds", (p.law.kind = ISPKIT_LAW_RLS, p.law.safeguards.s0_min = 1.0, p.law.safeguards.s0_max = -1.0));
    CASE("rls_dead_zone", (p.law.kind = ISPKIT_LAW_RLS, p.law.safeguards.dead_zone = -1.0));
    CASE("observer_w1_alpha", (p.observer.w1_filter.kind = ISPKIT_SMOOTHING_ALPHA, p.observer.w1_filter.value = 2.0));
    CASE("observer_theta_e_cutoff", (p.observer.theta_e_filter.kind = ISPKIT_SMOOTHING_CUTOFF_HZ, p.observer.theta_e_filter.value = 0.0));
    CASE("observer_filter_kind", p.observer.theta_big_e_filter.kind = 4);
    CASE("observer_min_denominator", p.observer.min_denominator = 0.0);
    CASE("observer_output_bound", p.observer.output_bound = -1.0);
    CASE("supervisor_error_threshold", p.supervisor.error_threshold = 0.0);
    CASE("supervisor_error_time", p.supervisor.error_time = -1.0);
    CASE("supervisor_blend_time", p.supervisor.blend_time = NAN);
    CASE("supervisor_recovery_time", p.supervisor.recovery_time = 1e10);
    CASE("u_ref", p.u_ref = INFINITY);
    CASE("mrac_divider", p.mrac_divider = 0);
    CASE("mode", p.mode = 7);
    CASE("compensator_coulomb", p.compensator.pos_left.coulomb = -1.0);
    CASE("compensator_exponent", p.compensator.neg_right.exponent = 20.0);
    CASE("compensator_stribeck_velocity", p.compensator.pos_right.stribeck_velocity = 0.0);
    CASE("compensator_bias_left", p.compensator.bias_left = INFINITY);
    {
        ispkit_controller_params p = defaults();
        controller_case("ts_zero", &p, 0.0);
        controller_case("ts_nan", &p, NAN);
    }
    fclose(cases);
    return 0;
}

/* ------------------------------------------------------------------------ */
/* loop: the Fig. 5 isolation loop through the blocks one by one, on a
 * plant of its own (crates/ispkit-ffi/tests/c.rs runs the same in Rust). */

#define LOOP_STEPS 4000

/* A triangle turbulence of amplitude pi deg/s and period 6000 samples. */
static double turbulence(long k) {
    double phase = (double)(k % 6000) / 6000.0;
    double tri = phase < 0.5 ? 4.0 * phase - 1.0 : 3.0 - 4.0 * phase;
    return 3.141592653589793 * tri;
}

static int closed_loop(const char *out_path) {
    static blocks b; /* static storage: no heap */
    ispkit_isolation_report report;
    char err[256];
    const double ts = 1e-3;
    double w1 = 0.0, theta2 = 0.0;
    long k;
    FILE *out = fopen(out_path, "w");
    if (!out) {
        return 1;
    }
    blocks_defaults(&b);
    b.np.center_hz = 120.0;
    b.op.w1_filter.value = 0.5;
    b.ip.settle = 1000;
    CHECK(ispkit_pi_init(&b.pi, &b.pp, ts, err, sizeof err) == ISPKIT_OK);
    CHECK(ispkit_notch_init(&b.notch, &b.np, ts, err, sizeof err) == ISPKIT_OK);
    CHECK(ispkit_nffcs_init(&b.nffcs, &b.fp, &b.cp, ts, err, sizeof err) == ISPKIT_OK);
    CHECK(ispkit_mrac_init(&b.mrac, &b.mp, &b.lp, err, sizeof err) == ISPKIT_OK);
    CHECK(ispkit_observer_init(&b.observer, &b.op, ts, err, sizeof err) == ISPKIT_OK);
    CHECK(ispkit_isolation_init(&b.meter, &b.ip, err, sizeof err) == ISPKIT_OK);
    for (k = 0; k < LOOP_STEPS; k++) {
        double omega = turbulence(k);
        double w2 = w1 - omega;
        ispkit_observer_input oi;
        double w_obs, u, ff, e, n, v, friction;
        uint32_t s_obs, s_mrac, s_ff, s_notch, s_pi;
        oi.w1 = w1;
        oi.w2 = w2;
        oi.theta_e = 0.0;
        oi.theta_E = 0.0;
        oi.w2a = 0.0;
        w_obs = ispkit_observer_update(&b.observer, &oi, &s_obs);
        u = ispkit_mrac_update(&b.mrac, w2, 0.0 - w_obs, &s_mrac);
        ff = ispkit_nffcs_update(&b.nffcs, w2, theta2, &s_ff);
        e = u - w2;
        n = ispkit_notch_update(&b.notch, e, &s_notch);
        v = ispkit_pi_update(&b.pi, n, ff, &s_pi);
        ispkit_isolation_update(&b.meter, w1, omega, NULL);
        fprintf(out, "%016llx %016llx %016llx %016llx %016llx %u\n", bits(v), bits(u),
                bits(ff), bits(w_obs), bits(ispkit_mrac_s0(&b.mrac)),
                (unsigned)(s_obs | s_mrac | s_ff | s_notch | s_pi));
        /* The plant: w1' = w1 + g v - d w2 - f sgn(w2), theta2' = theta2 + ts w2. */
        friction = w2 > 0.0 ? 0.02 : (w2 < 0.0 ? -0.02 : 0.0);
        w1 = w1 + 0.6875493541569878 * v - 0.01 * w2 - friction;
        theta2 = theta2 + ts * w2;
    }
    CHECK(ispkit_isolation_result(&b.meter, &report) == ISPKIT_OK);
    fprintf(out, "%016llx %016llx %llu\n", bits(report.phi), bits(report.rms_ratio),
            (unsigned long long)report.samples);
    fclose(out);
    return 0;
}

int main(int argc, char **argv) {
    int rc = 2;
    if (argc == 5 && strcmp(argv[1], "replay") == 0) {
        rc = replay(argv[2], argv[3], argv[4]);
    } else if (argc == 3 && strcmp(argv[1], "errors") == 0) {
        rc = errors(argv[2]);
    } else if (argc == 3 && strcmp(argv[1], "loop") == 0) {
        rc = closed_loop(argv[2]);
    } else {
        fprintf(stderr, "usage: %s replay SCENARIO LOG OUT | errors OUT | loop OUT\n", argv[0]);
    }
    if (failures > 0) {
        fprintf(stderr, "%d check(s) failed\n", failures);
        return 1;
    }
    return rc;
}
