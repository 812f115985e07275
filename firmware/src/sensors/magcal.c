/* magcal.c - ellipsoid fit by streamed normal equations, solved in bounded steps. */
#include "sensors/magcal.h"

#include <math.h>
#include <string.h>

/* Accumulated coordinates are (m - c0) / 512 mG: values near 1, exact scaling (power of 2). */
#define MAGCAL_SCALE (1.0f / 512.0f)
#define MAGCAL_UNSCALE 512.0f

enum {
    MAGCAL_STEP_FORWARD = 9,
    MAGCAL_STEP_BACK = 10,
    MAGCAL_STEP_CENTRE = 11,
    MAGCAL_STEP_JACOBI = 12,
    MAGCAL_STEP_FINISH = MAGCAL_STEP_JACOBI + MAGCAL_JACOBI_ROTATIONS
};

static uint8_t magcal_idx(uint8_t i, uint8_t j)
{
    return (i >= j) ? (uint8_t)(i * (i + 1u) / 2u + j) : (uint8_t)(j * (j + 1u) / 2u + i);
}

/* xx yy zz xy xz yz storage of a symmetric 3x3 */
static uint8_t magcal_sym(uint8_t i, uint8_t j)
{
    static const uint8_t map[3][3] = {{0, 3, 4}, {3, 1, 5}, {4, 5, 2}};
    return map[i][j];
}

/* Row and column of each xx yy zz xy xz yz entry. */
static const uint8_t magcal_rr[6] = {0, 1, 2, 0, 0, 1}, magcal_ss[6] = {0, 1, 2, 1, 2, 2};

void magcal_start(magcal_t *c, const float c0[3], float min_dist_mg)
{
    memset(c, 0, sizeof(*c));
    for (uint8_t i = 0; i < 3; i++) {
        c->c0[i] = c0[i];
        c->lo[i] = c->hi[i] = c0[i];
    }
    c->min_dist2 = min_dist_mg * min_dist_mg;
    c->state = MAGCAL_COLLECTING;
}

void magcal_cancel(magcal_t *c)
{
    c->state = MAGCAL_IDLE;
}

uint8_t magcal_sector(const float u[3])
{
    static const float t2[4] = {0.04f, 0.16f, 0.36f, 0.64f}; /* band edges 0.2..0.8, squared */
    float n2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    float z2 = u[2] * u[2];
    uint8_t above = 0;
    for (uint8_t i = 0; i < 4; i++) {
        if (z2 > t2[i] * n2) {
            above++;
        }
    }
    uint8_t band = (u[2] >= 0.0f) ? (uint8_t)(5u + above) : (uint8_t)(4u - above);
    uint8_t oct = (uint8_t)(((u[0] < 0.0f) ? 4u : 0u) | ((u[1] < 0.0f) ? 2u : 0u) |
                            ((fabsf(u[1]) > fabsf(u[0])) ? 1u : 0u));
    return (uint8_t)(band * 8u + oct);
}

uint8_t magcal_completion(const magcal_t *c)
{
    if (c->state == MAGCAL_SUCCESS) {
        return 100;
    }
    uint16_t a = (uint16_t)((uint16_t)c->visited * 100u / MAGCAL_DONE_SECTORS);
    uint16_t b = (uint16_t)((uint32_t)c->n * 100u / MAGCAL_MIN_SAMPLES);
    uint16_t p = (a < b) ? a : b;
    return (uint8_t)((p > 100u) ? 100u : p);
}

void magcal_mask(const magcal_t *c, uint8_t mask[MAGCAL_MASK_BYTES])
{
    memset(mask, 0, MAGCAL_MASK_BYTES);
    for (uint8_t i = 0; i < MAGCAL_SECTORS; i++) {
        if (c->sector_n[i] != 0u) {
            mask[i >> 3] |= (uint8_t)(1u << (i & 7u));
        }
    }
}

bool magcal_add(magcal_t *c, const float m[3])
{
    if (c->state != MAGCAL_COLLECTING) {
        return false;
    }
    c->offered++;
    if (c->pend != 0u) {
        return false; /* the last one is still being added */
    }
    if (!isfinite(m[0]) || !isfinite(m[1]) || !isfinite(m[2])) {
        return false;
    }
    float d[3], u[3];
    for (uint8_t i = 0; i < 3; i++) {
        d[i] = m[i] - c->last[i];
        u[i] = m[i] - 0.5f * (c->lo[i] + c->hi[i]);
    }
    if (c->n > 0u && d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < c->min_dist2) {
        return false; /* too close to the last one: the board is still or turning slowly */
    }
    uint8_t s = magcal_sector(u);
    if (c->sector_n[s] >= MAGCAL_SECTOR_CAP) {
        return false;
    }
    if (c->sector_n[s]++ == 0u) {
        c->visited++;
    }
    float n2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    float inv = (n2 > 0.0f) ? 1.0f / sqrtf(n2) : 0.0f;
    for (uint8_t i = 0; i < 3; i++) {
        c->dir[i] = u[i] * inv;
        c->last[i] = m[i];
        if (c->n == 0u || m[i] < c->lo[i]) {
            c->lo[i] = m[i];
        }
        if (c->n == 0u || m[i] > c->hi[i]) {
            c->hi[i] = m[i];
        }
    }

    float x = (m[0] - c->c0[0]) * MAGCAL_SCALE;
    float y = (m[1] - c->c0[1]) * MAGCAL_SCALE;
    float z = (m[2] - c->c0[2]) * MAGCAL_SCALE;
    float x2 = x * x, y2 = y * y, z2 = z * z;
    float *phi = c->phi;
    phi[0] = x2 + y2 - 2.0f * z2;
    phi[1] = x2 + z2 - 2.0f * y2;
    phi[2] = 2.0f * x * y;
    phi[3] = 2.0f * x * z;
    phi[4] = 2.0f * y * z;
    phi[5] = 2.0f * x;
    phi[6] = 2.0f * y;
    phi[7] = 2.0f * z;
    phi[8] = 1.0f;
    c->dsq = x2 + y2 + z2;
    c->pend = 1; /* its rows go into the normal equations over the next magcal_step calls */
    return true;
}

/* Rows [lo, hi) of the pending sample's outer product, its right-hand side and d^2: the 45
 * multiply-adds in three calls of ~15 (about 5,000 AVR cycles each). */
static void magcal_accumulate(magcal_t *c)
{
    static const uint8_t lo[3] = {0, 5, 7}, hi[3] = {5, 7, 9};
    uint8_t part = (uint8_t)(c->pend - 1u);
    const float *phi = c->phi;
    for (uint8_t i = lo[part]; i < hi[part]; i++) {
        uint8_t k = (uint8_t)(i * (i + 1u) / 2u);
        for (uint8_t j = 0; j <= i; j++) {
            c->nm[k + j] += phi[i] * phi[j];
        }
        c->rhs[i] += phi[i] * c->dsq;
    }
    if (part < 2u) {
        c->pend++;
        return;
    }
    c->dd += c->dsq * c->dsq;
    c->pend = 0;
    c->n++;
    if (c->visited >= MAGCAL_DONE_SECTORS && c->n >= MAGCAL_MIN_SAMPLES) {
        c->state = MAGCAL_SOLVING;
        c->step = 0;
    }
}

static bool magcal_fail(magcal_t *c, magcal_fail_t why)
{
    c->state = MAGCAL_FAILED;
    c->fail = (uint8_t)why;
    return true;
}

/* Column j of the in-place LDL^T factorisation (d on the diagonal, L below it). */
static bool magcal_ldl_column(magcal_t *c, uint8_t j)
{
    float *a = c->nm;
    float dj = a[magcal_idx(j, j)];
    for (uint8_t k = 0; k < j; k++) {
        float l = a[magcal_idx(j, k)];
        dj -= l * l * a[magcal_idx(k, k)];
    }
    /* Relative pivot test: a direction the samples never excited leaves nothing. */
    if (!(dj > 1e-7f * a[magcal_idx(j, j)]) || !(dj > 0.0f)) {
        return false;
    }
    a[magcal_idx(j, j)] = dj;
    float inv = 1.0f / dj;
    for (uint8_t i = (uint8_t)(j + 1u); i < 9; i++) {
        float s = a[magcal_idx(i, j)];
        for (uint8_t k = 0; k < j; k++) {
            s -= a[magcal_idx(i, k)] * a[magcal_idx(j, k)] * a[magcal_idx(k, k)];
        }
        a[magcal_idx(i, j)] = s * inv;
    }
    return true;
}

/* Forward substitution L y = rhs and the diagonal: p = D^-1 y. */
static void magcal_forward(magcal_t *c)
{
    const float *a = c->nm;
    float *p = c->p;
    for (uint8_t i = 0; i < 9; i++) {
        float s = c->rhs[i];
        for (uint8_t k = 0; k < i; k++) {
            s -= a[magcal_idx(i, k)] * p[k];
        }
        p[i] = s;
    }
    for (uint8_t i = 0; i < 9; i++) {
        p[i] /= a[magcal_idx(i, i)];
    }
}

/* Back substitution L' p = y, and the residual. */
static void magcal_back(magcal_t *c)
{
    const float *a = c->nm;
    float *p = c->p;
    for (int8_t i = 7; i >= 0; i--) {
        float s = p[i];
        for (uint8_t k = (uint8_t)(i + 1); k < 9; k++) {
            s -= a[magcal_idx(k, (uint8_t)i)] * p[k];
        }
        p[i] = s;
    }
    /* At the least-squares optimum sum (d - phi p)^2 = sum d^2 - p . rhs. */
    float pr = 0.0f;
    for (uint8_t i = 0; i < 9; i++) {
        pr += p[i] * c->rhs[i];
    }
    c->sse = c->dd - pr;
}

/* The quadric of the parameters: 0 = u'Au + 2g'u + h with A's diagonal (p0 + p1 - 1,
 * p0 - 2 p1 - 1, p1 - 2 p0 - 1) (trace -3: the normalisation that keeps the problem linear),
 * off-diagonal p2..p4, g = p5..p7, h = p8. Centre uc = -A^-1 g; then
 * (u - uc)' M (u - uc) = 1 with M = A / s, s = uc'A uc - h. Unlike the "= 1" form this one
 * stays determined wherever the coordinates' origin lies relative to the ellipsoid. */
static bool magcal_centre(magcal_t *c)
{
    const float *p = c->p;
    float a[3][3], cof[3][3];
    a[0][0] = p[0] + p[1] - 1.0f;
    a[1][1] = p[0] - 2.0f * p[1] - 1.0f;
    a[2][2] = p[1] - 2.0f * p[0] - 1.0f;
    a[0][1] = a[1][0] = p[2];
    a[0][2] = a[2][0] = p[3];
    a[1][2] = a[2][1] = p[4];
    for (uint8_t i = 0; i < 3; i++) {
        uint8_t i1 = (uint8_t)((i + 1u) % 3u), i2 = (uint8_t)((i + 2u) % 3u);
        for (uint8_t j = 0; j < 3; j++) {
            uint8_t j1 = (uint8_t)((j + 1u) % 3u), j2 = (uint8_t)((j + 2u) % 3u);
            cof[i][j] = a[i1][j1] * a[i2][j2] - a[i1][j2] * a[i2][j1];
        }
    }
    float det = a[0][0] * cof[0][0] + a[0][1] * cof[0][1] + a[0][2] * cof[0][2];
    if (!(fabsf(det) > 1e-12f)) {
        return false;
    }
    /* uc = -A^-1 g (A symmetric: its cofactors are too); s = uc'A uc - h = -uc.g - h */
    float uc[3], sq = -p[8];
    for (uint8_t i = 0; i < 3; i++) {
        float t = 0.0f;
        for (uint8_t j = 0; j < 3; j++) {
            t -= cof[i][j] * p[5 + j];
        }
        uc[i] = t / det;
        sq -= uc[i] * p[5 + i];
    }
    if (!(fabsf(sq) > 1e-12f)) {
        return false;
    }
    c->k = fabsf(sq);
    memset(c->v, 0, sizeof(c->v));
    for (uint8_t e = 0; e < 6; e++) {
        c->q[e] = a[magcal_rr[e]][magcal_ss[e]] / sq;
    }
    for (uint8_t i = 0; i < 3; i++) {
        c->v[i * 4u] = 1.0f;
        c->res.ofs[i] = c->c0[i] + uc[i] * MAGCAL_UNSCALE;
    }
    return true;
}

/* One Jacobi rotation zeroing q[r][s] of the cycle (0,1), (0,2), (1,2). */
static void magcal_jacobi(magcal_t *c, uint8_t n)
{
    static const uint8_t pairs[3][3] = {{0, 1, 2}, {0, 2, 1}, {1, 2, 0}};
    uint8_t r = pairs[n % 3u][0], s = pairs[n % 3u][1], o = pairs[n % 3u][2];
    float *q = c->q;
    float ars = q[magcal_sym(r, s)];
    float arr = q[magcal_sym(r, r)], ass = q[magcal_sym(s, s)];
    if (fabsf(ars) <= 1e-9f * (fabsf(arr) + fabsf(ass))) {
        return;
    }
    float theta = (ass - arr) / (2.0f * ars);
    float t = 1.0f / (fabsf(theta) + sqrtf(theta * theta + 1.0f));
    if (theta < 0.0f) {
        t = -t;
    }
    float cs = 1.0f / sqrtf(t * t + 1.0f);
    float sn = t * cs;
    q[magcal_sym(r, r)] = arr - t * ars;
    q[magcal_sym(s, s)] = ass + t * ars;
    q[magcal_sym(r, s)] = 0.0f;
    float aor = q[magcal_sym(o, r)], aos = q[magcal_sym(o, s)];
    q[magcal_sym(o, r)] = cs * aor - sn * aos;
    q[magcal_sym(o, s)] = sn * aor + cs * aos;
    for (uint8_t i = 0; i < 3; i++) {
        float vr = c->v[i * 3u + r], vs = c->v[i * 3u + s];
        c->v[i * 3u + r] = cs * vr - sn * vs;
        c->v[i * 3u + s] = sn * vr + cs * vs;
    }
}

static bool magcal_finish(magcal_t *c)
{
    float sig[3];
    for (uint8_t i = 0; i < 3; i++) {
        float l = c->q[magcal_sym(i, i)];
        if (!(l > 0.0f)) {
            return magcal_fail(c, MAGCAL_FAIL_SINGULAR);
        }
        sig[i] = sqrtf(l);
    }
    /* det W = 1: divide by the geometric mean of the axis gains, a cube root by Newton's
     * iteration (the product is near 1 in the scaled coordinates; 12 steps converge from any
     * sane value, and avr-libc's cbrt would cost 420 bytes). */
    float prod = sig[0] * sig[1] * sig[2];
    float g = 1.0f;
    for (uint8_t i = 0; i < 12; i++) {
        g -= (g * g * g - prod) / (3.0f * g * g);
    }
    for (uint8_t i = 0; i < 3; i++) {
        sig[i] /= g;
    }
    for (uint8_t e = 0; e < 6; e++) {
        float w = 0.0f;
        for (uint8_t k = 0; k < 3; k++) {
            w += c->v[magcal_rr[e] * 3u + k] * sig[k] * c->v[magcal_ss[e] * 3u + k];
        }
        c->res.w[e] = w;
    }
    c->res.field = MAGCAL_UNSCALE / g;
    /* Algebraic residual e = d - phi p is s (1 - (u-uc)'M(u-uc)): the radial error is about
     * e / (2 |s|) of the radius. */
    float mse = (c->sse > 0.0f) ? c->sse / (float)c->n : 0.0f;
    c->res.fitness = c->res.field * sqrtf(mse) / (2.0f * c->k);

    /* Sanity bounds, as ArduPilot bounds its compass fit. */
    if (!(c->res.field >= 150.0f && c->res.field <= 950.0f)) {
        return magcal_fail(c, MAGCAL_FAIL_RADIUS);
    }
    for (uint8_t i = 0; i < 3; i++) {
        if (!(fabsf(c->res.ofs[i]) <= 1800.0f)) {
            return magcal_fail(c, MAGCAL_FAIL_OFFSETS);
        }
        if (!(c->res.w[i] >= 0.2f && c->res.w[i] <= 5.0f) || !(fabsf(c->res.w[3 + i]) <= 1.0f)) {
            return magcal_fail(c, MAGCAL_FAIL_MATRIX);
        }
    }
    if (!(c->res.fitness <= MAGCAL_FITNESS_MAX)) {
        return magcal_fail(c, MAGCAL_FAIL_RESIDUALS);
    }
    c->state = MAGCAL_SUCCESS;
    c->fail = MAGCAL_FAIL_NONE;
    return true;
}

bool magcal_step(magcal_t *c)
{
    if (c->state == MAGCAL_COLLECTING && c->pend != 0u) {
        magcal_accumulate(c);
        return false;
    }
    if (c->state != MAGCAL_SOLVING) {
        return c->state == MAGCAL_SUCCESS || c->state == MAGCAL_FAILED;
    }
    uint8_t s = c->step++;
    if (s < MAGCAL_STEP_FORWARD) {
        if (!magcal_ldl_column(c, s)) {
            return magcal_fail(c, MAGCAL_FAIL_SINGULAR);
        }
        return false;
    }
    if (s == MAGCAL_STEP_FORWARD) {
        magcal_forward(c);
        return false;
    }
    if (s == MAGCAL_STEP_BACK) {
        magcal_back(c);
        return false;
    }
    if (s == MAGCAL_STEP_CENTRE) {
        return magcal_centre(c) ? false : magcal_fail(c, MAGCAL_FAIL_SINGULAR);
    }
    if (s < MAGCAL_STEP_FINISH) {
        magcal_jacobi(c, (uint8_t)(s - MAGCAL_STEP_JACOBI));
        return false;
    }
    return magcal_finish(c);
}
