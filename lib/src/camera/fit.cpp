// SPDX-License-Identifier: Apache-2.0
#include "camera/fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ssdo {
namespace io {

namespace {

std::string fmt(const char* f, double a)
{
    char buf[64];
    std::snprintf(buf, sizeof(buf), f, a);
    return buf;
}

Mat4d transpose(const Mat4d& m)
{
    Mat4d r{};
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            r[size_t(i * 4 + j)] = m[size_t(j * 4 + i)];
    return r;
}

double sgn(double v) { return v < 0 ? -1.0 : 1.0; }

// ---- small dense linear algebra, double -------------------------------------------------

// The fuzz build (scripts/fuzz.sh) gives the dense kernels of this file (the solvers, the
// DLT's rows, the refinement and its cost) no coverage callbacks (ASan and UBSan stay):
// their loops are fixed, there is nothing to discover in them, and their comparisons'
// callbacks took ~80 % of a read-harness execution on a grown corpus (then, after the
// minimal solve by elimination, still ~20 %: the refinement's).
#if defined(__clang__)
#define SSDO_NO_COVERAGE __attribute__((no_sanitize("coverage")))
#else
#define SSDO_NO_COVERAGE
#endif

// Cyclic Jacobi eigen-decomposition of a symmetric n×n matrix (row-major). Eigenvalues in
// `w`, eigenvectors in the columns of `v`. n is 12 at most here: speed is irrelevant,
// accuracy for the smallest eigenvalue is what matters.
SSDO_NO_COVERAGE void jacobi_eigen(std::vector<double> a, int n, std::vector<double>& w, std::vector<double>& v)
{
    v.assign(size_t(n * n), 0.0);
    for (int i = 0; i < n; ++i)
        v[size_t(i * n + i)] = 1.0;
    auto A = [&](int i, int j) -> double& { return a[size_t(i * n + j)]; };
    for (int sweep = 0; sweep < 100; ++sweep) {
        double off = 0, diag = 0;
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j)
                (i == j ? diag : off) += A(i, j) * A(i, j);
        if (off <= 1e-30 * diag || off == 0)
            break;
        for (int p = 0; p < n - 1; ++p)
            for (int q = p + 1; q < n; ++q) {
                double apq = A(p, q);
                if (apq == 0)
                    continue;
                double theta = (A(q, q) - A(p, p)) / (2 * apq);
                double t = sgn(theta) / (std::fabs(theta) + std::sqrt(theta * theta + 1));
                double c = 1 / std::sqrt(t * t + 1), s = t * c;
                for (int k = 0; k < n; ++k) {
                    double akp = A(k, p), akq = A(k, q);
                    A(k, p) = c * akp - s * akq;
                    A(k, q) = s * akp + c * akq;
                }
                for (int k = 0; k < n; ++k) {
                    double apk = A(p, k), aqk = A(q, k);
                    A(p, k) = c * apk - s * aqk;
                    A(q, k) = s * apk + c * aqk;
                }
                for (int k = 0; k < n; ++k) {
                    double vkp = v[size_t(k * n + p)], vkq = v[size_t(k * n + q)];
                    v[size_t(k * n + p)] = c * vkp - s * vkq;
                    v[size_t(k * n + q)] = s * vkp + c * vkq;
                }
            }
    }
    w.resize(size_t(n));
    for (int i = 0; i < n; ++i)
        w[size_t(i)] = A(i, i);
}

// A null vector x (unit length) of 11 of the 12 equations A·x = 0, by Gaussian elimination
// with full pivoting: the equation left over is the one the pivoting finds last (the least
// independent). False where the 11 do not have rank 11 (a pivot below 1e-6 of the first:
// the points are coplanar or on a line), as the eigen test of the full fit does.
SSDO_NO_COVERAGE bool null_vector_11(double (&A)[12][12], double x[12])
{
    int col[12];
    for (int j = 0; j < 12; ++j)
        col[j] = j;
    double first = 0;
    for (int c = 0; c < 11; ++c) {
        int pr = c, pc = c;
        for (int r = c; r < 12; ++r)
            for (int j = c; j < 12; ++j)
                if (std::fabs(A[r][col[j]]) > std::fabs(A[pr][col[pc]]))
                    pr = r, pc = j;
        std::swap(A[c], A[pr]);
        std::swap(col[c], col[pc]);
        const double p = A[c][col[c]];
        if (c == 0)
            first = std::fabs(p);
        if (!(std::fabs(p) > 1e-6 * first))
            return false;
        for (int r = c + 1; r < 12; ++r) {
            const double f = A[r][col[c]] / p;
            for (int j = c; j < 12; ++j)
                A[r][col[j]] -= f * A[c][col[j]];
        }
    }
    // The free unknown is the last column's: 1; the others by back substitution.
    double y[12];
    y[col[11]] = 1.0;
    for (int r = 10; r >= 0; --r) {
        double s = 0;
        for (int j = r + 1; j < 12; ++j)
            s -= A[r][col[j]] * y[col[j]];
        y[col[r]] = s / A[r][col[r]];
    }
    double len = 0;
    for (double v : y)
        len += v * v;
    len = std::sqrt(len);
    if (!(len > 0) || !std::isfinite(len))
        return false;
    for (int j = 0; j < 12; ++j)
        x[j] = y[j] / len;
    return true;
}

// Solves a·x = b (n×n) by Gaussian elimination with partial pivoting.
SSDO_NO_COVERAGE bool solve(std::vector<double> a, std::vector<double> b, int n, std::vector<double>& x)
{
    for (int c = 0; c < n; ++c) {
        int piv = c;
        for (int r = c + 1; r < n; ++r)
            if (std::fabs(a[size_t(r * n + c)]) > std::fabs(a[size_t(piv * n + c)]))
                piv = r;
        if (!(std::fabs(a[size_t(piv * n + c)]) > 1e-300))
            return false;
        if (piv != c) {
            for (int j = 0; j < n; ++j)
                std::swap(a[size_t(c * n + j)], a[size_t(piv * n + j)]);
            std::swap(b[size_t(c)], b[size_t(piv)]);
        }
        for (int r = c + 1; r < n; ++r) {
            double f = a[size_t(r * n + c)] / a[size_t(c * n + c)];
            for (int j = c; j < n; ++j)
                a[size_t(r * n + j)] -= f * a[size_t(c * n + j)];
            b[size_t(r)] -= f * b[size_t(c)];
        }
    }
    x.assign(size_t(n), 0.0);
    for (int r = n - 1; r >= 0; --r) {
        double s = b[size_t(r)];
        for (int j = r + 1; j < n; ++j)
            s -= a[size_t(r * n + j)] * x[size_t(j)];
        x[size_t(r)] = s / a[size_t(r * n + r)];
    }
    for (double v : x)
        if (!std::isfinite(v))
            return false;
    return true;
}

void mat3_mul(const double a[9], const double b[9], double r[9])
{
    double t[9];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            t[i * 3 + j] = a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
    std::copy(t, t + 9, r);
}

double mat3_det(const double m[9])
{
    return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
           m[2] * (m[3] * m[7] - m[4] * m[6]);
}

bool mat3_inverse(const double m[9], double r[9])
{
    double d = mat3_det(m);
    if (!(std::fabs(d) > 1e-300))
        return false;
    r[0] = (m[4] * m[8] - m[5] * m[7]) / d;
    r[1] = (m[2] * m[7] - m[1] * m[8]) / d;
    r[2] = (m[1] * m[5] - m[2] * m[4]) / d;
    r[3] = (m[5] * m[6] - m[3] * m[8]) / d;
    r[4] = (m[0] * m[8] - m[2] * m[6]) / d;
    r[5] = (m[2] * m[3] - m[0] * m[5]) / d;
    r[6] = (m[3] * m[7] - m[4] * m[6]) / d;
    r[7] = (m[1] * m[6] - m[0] * m[7]) / d;
    r[8] = (m[0] * m[4] - m[1] * m[3]) / d;
    return true;
}

// Nearest orthogonal matrix (polar decomposition by Newton iteration); keeps det's sign.
void orthonormalise(double r[9])
{
    for (int it = 0; it < 30; ++it) {
        double inv[9];
        if (!mat3_inverse(r, inv))
            return;
        double diff = 0;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                double n = 0.5 * (r[i * 3 + j] + inv[j * 3 + i]);
                diff = std::max(diff, std::fabs(n - r[i * 3 + j]));
                r[i * 3 + j] = n;
            }
        if (diff < 1e-15)
            break;
    }
}

void rodrigues(const double w[3], double r[9])
{
    double th = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    if (th < 1e-300) {
        double id[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        std::copy(id, id + 9, r);
        return;
    }
    double k[3] = {w[0] / th, w[1] / th, w[2] / th};
    double K[9] = {0, -k[2], k[1], k[2], 0, -k[0], -k[1], k[0], 0};
    double K2[9];
    mat3_mul(K, K, K2);
    double s = std::sin(th), c = 1 - std::cos(th);
    for (int i = 0; i < 9; ++i)
        r[i] = (i % 4 == 0 ? 1.0 : 0.0) + s * K[i] + c * K2[i];
}

// ---- pinhole model in the computer-vision frame (x right, y down, z forward) ------------

struct Pinhole {
    double fx = 0, fy = 0, cx = 0, cy = 0;
    double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double t[3] = {0, 0, 0};  // applied to centred world points
};

enum class Model { ZeroSkew, Square, PoseOnly };

struct Centred {
    double c[3] = {0, 0, 0};
    std::vector<Correspondence> pts;  // X relative to c: conditioning at 1e6 world units
};

Centred centre(const std::vector<Correspondence>& in)
{
    Centred out;
    for (const auto& p : in)
        for (int k = 0; k < 3; ++k)
            out.c[k] += p.X[k];
    for (double& v : out.c)
        v /= double(std::max<size_t>(1, in.size()));
    out.pts = in;
    for (auto& p : out.pts)
        for (int k = 0; k < 3; ++k)
            p.X[k] -= out.c[k];
    return out;
}

// Sum of (weighted, when `wts` is given) squared reprojection errors.
SSDO_NO_COVERAGE double cost(const Pinhole& m, const std::vector<Correspondence>& pts, size_t* behind = nullptr,
                              const std::vector<double>* wts = nullptr)
{
    double s = 0;
    size_t b = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
        const Correspondence& p = pts[i];
        const double wt = wts ? (*wts)[i] : 1.0;
        double x = m.R[0] * p.X[0] + m.R[1] * p.X[1] + m.R[2] * p.X[2] + m.t[0];
        double y = m.R[3] * p.X[0] + m.R[4] * p.X[1] + m.R[5] * p.X[2] + m.t[1];
        double z = m.R[6] * p.X[0] + m.R[7] * p.X[1] + m.R[8] * p.X[2] + m.t[2];
        if (!(z > 0)) {
            ++b;
            s += wt * 1e6;  // behind the camera: a large, smooth-enough penalty to leave the basin
            continue;
        }
        double du = m.fx * x / z + m.cx - p.u, dv = m.fy * y / z + m.cy - p.v;
        s += wt * (du * du + dv * dv);
    }
    if (behind)
        *behind = b;
    return s;
}

// Levenberg–Marquardt on the reprojection error. Rotation updates are multiplicative
// (R ← exp([ω]×)·R) so the parametrisation never degenerates. `wts` (optional): one
// weight a point (iteratively reweighted least squares).
SSDO_NO_COVERAGE void refine(Pinhole& m, const std::vector<Correspondence>& pts, Model model, int max_iter = 200,
                              const std::vector<double>* wts = nullptr)
{
    // Full parameter vector: fx fy cx cy ω0 ω1 ω2 t0 t1 t2; `map` picks the model's columns.
    std::vector<std::vector<int>> map;
    if (model == Model::ZeroSkew)
        map = {{0}, {1}, {2}, {3}, {4}, {5}, {6}, {7}, {8}, {9}};
    else if (model == Model::Square)
        map = {{0, 1}, {2}, {3}, {4}, {5}, {6}, {7}, {8}, {9}};
    else
        map = {{4}, {5}, {6}, {7}, {8}, {9}};
    const int np = int(map.size());
    double lambda = 1e-3;
    double c0 = cost(m, pts, nullptr, wts);
    for (int it = 0; it < max_iter; ++it) {
        std::vector<double> JtJ(size_t(np * np), 0.0), Jtr(size_t(np), 0.0);
        for (size_t pi = 0; pi < pts.size(); ++pi) {
            const Correspondence& p = pts[pi];
            const double wt = wts ? (*wts)[pi] : 1.0;
            double Y[3];
            for (int i = 0; i < 3; ++i)
                Y[i] = m.R[i * 3] * p.X[0] + m.R[i * 3 + 1] * p.X[1] + m.R[i * 3 + 2] * p.X[2];
            double x = Y[0] + m.t[0], y = Y[1] + m.t[1], z = Y[2] + m.t[2];
            if (!(z > 0))
                continue;
            double ru = m.fx * x / z + m.cx - p.u, rv = m.fy * y / z + m.cy - p.v;
            double dudX[3] = {m.fx / z, 0, -m.fx * x / (z * z)};
            double dvdX[3] = {0, m.fy / z, -m.fy * y / (z * z)};
            // dXc/dω = −[Y]×
            double dXdw[3][3] = {{0, Y[2], -Y[1]}, {-Y[2], 0, Y[0]}, {Y[1], -Y[0], 0}};
            double ju[10] = {x / z, 0, 1, 0}, jv[10] = {0, y / z, 0, 1};
            for (int k = 0; k < 3; ++k) {
                ju[4 + k] = dudX[0] * dXdw[0][k] + dudX[1] * dXdw[1][k] + dudX[2] * dXdw[2][k];
                jv[4 + k] = dvdX[0] * dXdw[0][k] + dvdX[1] * dXdw[1][k] + dvdX[2] * dXdw[2][k];
                ju[7 + k] = dudX[k];
                jv[7 + k] = dvdX[k];
            }
            double a[10], b[10];
            for (int i = 0; i < np; ++i) {
                a[i] = b[i] = 0;
                for (int c : map[size_t(i)])
                    a[i] += ju[c], b[i] += jv[c];
            }
            for (int i = 0; i < np; ++i) {
                Jtr[size_t(i)] += wt * (a[i] * ru + b[i] * rv);
                for (int j = 0; j < np; ++j)
                    JtJ[size_t(i * np + j)] += wt * (a[i] * a[j] + b[i] * b[j]);
            }
        }
        bool accepted = false;
        double c1 = c0;
        while (lambda < 1e12) {
            std::vector<double> H = JtJ, d;
            std::vector<double> g(static_cast<size_t>(np), 0.0);
            for (int i = 0; i < np; ++i) {
                H[size_t(i * np + i)] += lambda * (JtJ[size_t(i * np + i)] + 1e-12);
                g[size_t(i)] = -Jtr[size_t(i)];
            }
            if (!solve(H, g, np, d)) {
                lambda *= 10;
                continue;
            }
            double full[10] = {0};
            for (int i = 0; i < np; ++i)
                for (int c : map[size_t(i)])
                    full[c] = d[size_t(i)];
            Pinhole cand = m;
            cand.fx += full[0];
            cand.fy += full[1];
            cand.cx += full[2];
            cand.cy += full[3];
            double dR[9];
            rodrigues(full + 4, dR);
            mat3_mul(dR, m.R, cand.R);
            for (int k = 0; k < 3; ++k)
                cand.t[k] += full[7 + k];
            c1 = cost(cand, pts, nullptr, wts);
            if (c1 < c0) {
                m = cand;
                accepted = true;
                lambda = std::max(lambda * 0.1, 1e-12);
                break;
            }
            lambda *= 10;
        }
        if (!accepted)
            break;
        const double gain = c0 - c1;
        c0 = c1;
        if (gain <= 1e-14 * c0 || c0 < 1e-24)
            break;
    }
}

// The two DLT equations of one correspondence, normalised (X scaled by kX, (u, v) moved
// by (cu, cv) and scaled by ku).
SSDO_NO_COVERAGE void dlt_rows(const Correspondence& p, double kX, double cu, double cv, double ku, double r1[12],
                               double r2[12])
{
    const double X[4] = {p.X[0] * kX, p.X[1] * kX, p.X[2] * kX, 1.0};
    const double u = (p.u - cu) * ku, v = (p.v - cv) * ku;
    for (int k = 0; k < 4; ++k) {
        r1[k] = X[k], r1[4 + k] = 0, r1[8 + k] = -u * X[k];
        r2[k] = 0, r2[4 + k] = X[k], r2[8 + k] = -v * X[k];
    }
}

// The 3×4 projection P by DLT with Hartley normalisation (points centred by the caller),
// its sign such that most points have a positive homogeneous w. `min_points`: 12 for a
// least-squares fit, 6 for a minimal sample (11 unknowns; 12 equations).
Status dlt_matrix(const std::vector<Correspondence>& pts, size_t min_points, double P[12])
{
    const size_t n = pts.size();
    if (n < min_points)
        return Status::Error("too few foreground pixels to fit a camera (" + std::to_string(n) + ", need " +
                             std::to_string(min_points) + ")");
    double sX = 0, cu = 0, cv = 0, su = 0;
    for (const auto& p : pts) {
        sX += std::sqrt(p.X[0] * p.X[0] + p.X[1] * p.X[1] + p.X[2] * p.X[2]);
        cu += p.u, cv += p.v;
    }
    sX /= double(n), cu /= double(n), cv /= double(n);
    for (const auto& p : pts)
        su += std::hypot(p.u - cu, p.v - cv);
    su /= double(n);
    if (!(sX > 0) || !(su > 0))
        return Status::Error("the foreground positions are all the same point: cannot fit a camera");
    const double kX = std::sqrt(3.0) / sX, ku = std::sqrt(2.0) / su;
    auto rows = [&](const Correspondence& p, double r1[12], double r2[12]) { dlt_rows(p, kX, cu, cv, ku, r1, r2); };
    double Pn[12];
    if (min_points == 6 && n == 6) {
        // A minimal sample (MSAC's hypotheses): the null vector of 11 of its 12 equations,
        // by elimination, instead of the eigen-decomposition below (~100× the work).
        double A[12][12];
        for (size_t k = 0; k < 6; ++k)
            rows(pts[k], A[2 * k], A[2 * k + 1]);
        if (!null_vector_11(A, Pn))
            return Status::Error("the foreground positions are (nearly) coplanar: a pinhole camera cannot be fitted");
    } else {
        std::vector<double> AtA(144, 0.0);
        for (const auto& p : pts) {
            double r1[12], r2[12];
            rows(p, r1, r2);
            for (int i = 0; i < 12; ++i)
                for (int j = 0; j < 12; ++j)
                    AtA[size_t(i * 12 + j)] += r1[i] * r1[j] + r2[i] * r2[j];
        }
        std::vector<double> w, V;
        jacobi_eigen(AtA, 12, w, V);
        std::vector<int> order(12);
        for (int i = 0; i < 12; ++i)
            order[size_t(i)] = i;
        std::sort(order.begin(), order.end(), [&](int a, int b) { return w[size_t(a)] < w[size_t(b)]; });
        const double lmax = w[size_t(order[11])], l1 = w[size_t(order[1])];
        // A second (near-)null direction means the points do not pin the projection down:
        // coplanar points (a wall filling the frame) or a line.
        if (!(l1 > 1e-11 * lmax))
            return Status::Error("the foreground positions are (nearly) coplanar: a pinhole camera cannot be fitted");
        for (int i = 0; i < 12; ++i)
            Pn[i] = V[size_t(i * 12 + order[0])];
    }
    // Undo the normalisation: P = Tu⁻¹ · Pn · diag(kX, kX, kX, 1).
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) {
            double s = c < 3 ? kX : 1.0;
            double v = Pn[r * 4 + c] * s;
            P[r * 4 + c] = v;
        }
    for (int c = 0; c < 4; ++c) {
        double r0 = P[c], r1 = P[4 + c], r2 = P[8 + c];
        P[c] = r0 / ku + cu * r2;
        P[4 + c] = r1 / ku + cv * r2;
    }
    // Sign: the points must lie in front (positive homogeneous w).
    size_t pos = 0;
    for (const auto& p : pts)
        pos += (P[8] * p.X[0] + P[9] * p.X[1] + P[10] * p.X[2] + P[11]) > 0 ? 1 : 0;
    if (2 * pos < n)
        for (int i = 0; i < 12; ++i)
            P[i] = -P[i];
    return Status::OK();
}

// DLT (dlt_matrix) on centred points, then K[R|t] from the 3×4 matrix.
Status dlt(const Centred& cp, Pinhole& out, std::vector<std::string>& notes)
{
    double P[12];
    if (Status s = dlt_matrix(cp.pts, 12, P); !s)
        return s;
    double M[9] = {P[0], P[1], P[2], P[4], P[5], P[6], P[8], P[9], P[10]};
    // RQ via K·Kᵀ = M·Mᵀ with K upper triangular ("reverse Cholesky"), then R = K⁻¹·M.
    double A[9];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            A[i * 3 + j] = M[i * 3] * M[j * 3] + M[i * 3 + 1] * M[j * 3 + 1] + M[i * 3 + 2] * M[j * 3 + 2];
    double K[9] = {0};
    K[8] = std::sqrt(A[8]);
    if (!(K[8] > 0))
        return Status::Error("the fitted projection is degenerate");
    K[5] = A[5] / K[8];
    K[2] = A[2] / K[8];
    double k11 = A[4] - K[5] * K[5];
    if (!(k11 > 0))
        return Status::Error("the fitted projection is degenerate");
    K[4] = std::sqrt(k11);
    K[1] = (A[1] - K[2] * K[5]) / K[4];
    double k00 = A[0] - K[1] * K[1] - K[2] * K[2];
    if (!(k00 > 0))
        return Status::Error("the fitted projection is degenerate");
    K[0] = std::sqrt(k00);
    double Ki[9];
    if (!mat3_inverse(K, Ki))
        return Status::Error("the fitted projection is degenerate");
    mat3_mul(Ki, M, out.R);
    double p4[3] = {P[3], P[7], P[11]};
    for (int i = 0; i < 3; ++i)
        out.t[i] = Ki[i * 3] * p4[0] + Ki[i * 3 + 1] * p4[1] + Ki[i * 3 + 2] * p4[2];
    orthonormalise(out.R);
    const double s = K[8];
    out.fx = K[0] / s;
    out.fy = K[4] / s;
    out.cx = K[2] / s;
    out.cy = K[5] / s;
    notes.push_back("DLT: fx " + fmt("%.4f", out.fx) + " px, fy " + fmt("%.4f", out.fy) + " px, skew " +
                    fmt("%.3g", K[1] / s) + " px");
    if (mat3_det(out.R) < 0)
        notes.push_back("the fitted camera is mirrored relative to the world (left-handed world?)");
    return Status::OK();
}

// Pinhole (centred computer-vision frame) → ssdo Camera (−z forward, y up).
void to_camera(const Pinhole& m, const double c[3], int w, int h, Camera& cam)
{
    cam.projection = Camera::Projection::Perspective;
    cam.width = w;
    cam.height = h;
    cam.fx = m.fx;
    cam.fy = m.fy;
    cam.cx = m.cx;
    cam.cy = m.cy;
    Mat4d M = mat4_identity();
    const double flip[3] = {1, -1, -1};
    for (int i = 0; i < 3; ++i) {
        double tc = m.t[i] - (m.R[i * 3] * c[0] + m.R[i * 3 + 1] * c[1] + m.R[i * 3 + 2] * c[2]);
        for (int j = 0; j < 3; ++j)
            M[size_t(i * 4 + j)] = flip[i] * m.R[i * 3 + j];
        M[size_t(i * 4 + 3)] = flip[i] * tc;
    }
    cam.world_to_camera = M;
}

double mean_error(const Pinhole& m, const std::vector<Correspondence>& pts, double* maxe)
{
    double s = 0, mx = 0;
    size_t n = 0;
    for (const auto& p : pts) {
        double x = m.R[0] * p.X[0] + m.R[1] * p.X[1] + m.R[2] * p.X[2] + m.t[0];
        double y = m.R[3] * p.X[0] + m.R[4] * p.X[1] + m.R[5] * p.X[2] + m.t[1];
        double z = m.R[6] * p.X[0] + m.R[7] * p.X[1] + m.R[8] * p.X[2] + m.t[2];
        double e = z > 0 ? std::hypot(m.fx * x / z + m.cx - p.u, m.fy * y / z + m.cy - p.v) : 1e30;
        s += e, mx = std::max(mx, e), ++n;
    }
    if (maxe)
        *maxe = mx;
    return n ? s / double(n) : 1e30;
}

// ---- robust fits: MSAC over minimal samples ---------------------------------------------

// splitmix64: a fixed-seed generator, the same sequence on every machine and thread count.
struct SplitMix {
    std::uint64_t s;
    std::uint64_t next()
    {
        std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    std::size_t below(std::size_t n) { return std::size_t(next() % n); }
};

constexpr std::uint64_t kRansacSeed = 0x55d0ca3e7a11f17ull;
constexpr int kRansacMinIter = 50;
constexpr double kRansacConfidence = 0.9999;
// At most the draws that find an all-inlier sample of m points with confidence p when a
// share w ≥ 0.35 of the points are inliers (a fit needs 0.5 of the foreground): 5006 for
// the 6-point DLT, 610 for the 4-point affine model (whose draws on a perspective image,
// where few points fit, would otherwise run to the cap).
int max_draws(size_t m)
{
    return int(std::ceil(std::log(1 - kRansacConfidence) / std::log1p(-std::pow(0.35, double(m)))));
}

// Coordinate-wise median as the centre: far-away outliers do not move it.
Centred centre_median(const std::vector<Correspondence>& in)
{
    Centred out;
    std::vector<double> v(in.size());
    for (int k = 0; k < 3 && !in.empty(); ++k) {
        for (size_t i = 0; i < in.size(); ++i)
            v[i] = in[i].X[k];
        std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
        out.c[k] = v[v.size() / 2];
    }
    out.pts = in;
    for (auto& p : out.pts)
        for (int k = 0; k < 3; ++k)
            p.X[k] -= out.c[k];
    return out;
}

double median_of(std::vector<double> v)
{
    if (v.empty())
        return 0;
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
    return v[v.size() / 2];
}

// Residual in pixels of a 3×4 projection (h[0..11]); +inf behind it or non-finite.
double residual_projective(const double* h, const Correspondence& p)
{
    const double w = h[8] * p.X[0] + h[9] * p.X[1] + h[10] * p.X[2] + h[11];
    if (!(w > 0))
        return HUGE_VAL;
    const double u = (h[0] * p.X[0] + h[1] * p.X[1] + h[2] * p.X[2] + h[3]) / w;
    const double v = (h[4] * p.X[0] + h[5] * p.X[1] + h[6] * p.X[2] + h[7]) / w;
    const double e = pixel_distance(u - p.u, v - p.v);
    return e == e ? e : HUGE_VAL;
}

// Residual of an affine projection u = h[0..3]·(X, 1), v = h[4..7]·(X, 1).
double residual_affine(const double* h, const Correspondence& p)
{
    const double u = h[0] * p.X[0] + h[1] * p.X[1] + h[2] * p.X[2] + h[3];
    const double v = h[4] * p.X[0] + h[5] * p.X[1] + h[6] * p.X[2] + h[7];
    const double e = pixel_distance(u - p.u, v - p.v);
    return e == e ? e : HUGE_VAL;
}

bool solve_projective(const std::vector<Correspondence>& s, double* h)
{
    if (!dlt_matrix(s, 6, h))
        return false;
    for (const auto& p : s)  // a hypothesis with a sample point behind it is no camera
        if (!(h[8] * p.X[0] + h[9] * p.X[1] + h[10] * p.X[2] + h[11] > 0))
            return false;
    return true;
}

bool solve_affine(const std::vector<Correspondence>& s, double* h)
{
    std::vector<double> a(16), bu(4), bv(4), x;
    for (int i = 0; i < 4; ++i) {
        const double r[4] = {s[size_t(i)].X[0], s[size_t(i)].X[1], s[size_t(i)].X[2], 1.0};
        for (int j = 0; j < 4; ++j)
            a[size_t(i * 4 + j)] = r[j];
        bu[size_t(i)] = s[size_t(i)].u, bv[size_t(i)] = s[size_t(i)].v;
    }
    if (!solve(a, bu, 4, x))
        return false;
    std::copy(x.begin(), x.end(), h);
    if (!solve(a, bv, 4, x))
        return false;
    std::copy(x.begin(), x.end(), h + 4);
    return true;
}

// MSAC (Torr & Zisserman 2000): hypotheses from minimal samples of `m` points, each
// scored by Σ min(e², T²); the draw count adapts to the best inlier ratio w seen,
// N = ln(1 − p) / ln(1 − wᵐ). Serial, one fixed seed: the same hypothesis on any machine.
// The best hypothesis to `best`, its inlier count to `inliers`; returns the hypotheses scored.
template <class Solve, class Resid>
int msac(const std::vector<Correspondence>& pts, size_t m, Solve solve_fn, Resid resid, double T, double* best,
         size_t& inliers)
{
    SplitMix rng{kRansacSeed};
    const size_t n = pts.size();
    double best_cost = HUGE_VAL;
    inliers = 0;
    const int cap = max_draws(m);
    int needed = cap, it = 0;
    std::vector<Correspondence> sample(m);
    std::vector<size_t> idx(m);
    const double T2 = T * T;
    // `it` counts the hypotheses scored: a degenerate sample (coplanar points of a scene
    // that is mostly one plane) is drawn again, up to 3 times the cap in all, and not at
    // all when the first 1000 draws gave none (degenerate data: the fuzzer's 16x12 file of
    // a few distinct points took 20 s under the sanitizers).
    for (int draws = 0; it < needed && draws < 3 * cap && (it > 0 || draws < 1000); ++draws) {
        for (size_t k = 0; k < m; ++k) {
            size_t j;
            do
                j = rng.below(n);
            while (std::find(idx.begin(), idx.begin() + std::ptrdiff_t(k), j) != idx.begin() + std::ptrdiff_t(k));
            idx[k] = j;
            sample[k] = pts[j];
        }
        double h[12];
        if (!solve_fn(sample, h))
            continue;
        ++it;
        double c = 0;
        size_t inl = 0;
        for (size_t i = 0; i < n && c < best_cost; ++i) {
            const double e = resid(h, pts[i]);
            if (e < T)
                c += e * e, ++inl;
            else
                c += T2;
        }
        if (!(c < best_cost))
            continue;
        best_cost = c;
        inliers = inl;
        std::copy(h, h + 12, best);
        const double w = double(inl) / double(n), wm = std::pow(w, double(m));
        const double N = wm >= 1 ? 0.0 : std::log(1 - kRansacConfidence) / std::log1p(-wm);
        needed = int(std::clamp(std::ceil(N), double(kRansacMinIter), double(cap)));
    }
    return it;
}

// Pinhole (centred frame, centre c) of an ssdo Camera: the inverse of to_camera().
Pinhole from_camera(const Camera& cam, const double c[3])
{
    Pinhole m;
    m.fx = cam.fx, m.fy = cam.fy, m.cx = cam.cx, m.cy = cam.cy;
    const double flip[3] = {1, -1, -1};
    for (int i = 0; i < 3; ++i) {
        const double* row = &cam.world_to_camera[size_t(i * 4)];
        for (int j = 0; j < 3; ++j)
            m.R[i * 3 + j] = flip[i] * row[j];
        m.t[i] = flip[i] * row[3] + m.R[i * 3] * c[0] + m.R[i * 3 + 1] * c[1] + m.R[i * 3 + 2] * c[2];
    }
    return m;
}

// The residuals of every point through `cam` (+inf behind it).
void residuals(const Camera& cam, const std::vector<Correspondence>& pts, std::vector<double>& e)
{
    e.resize(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
        const double d = reprojection_distance(cam, pts[i].X, pts[i].u, pts[i].v);
        e[i] = d >= 0 && d == d ? d : HUGE_VAL;
    }
}

// After MSAC: `fit` (a least-squares fit) on the points within T, the threshold re-set to
// 4× the median residual of those (clamped to [kMinInlierThresholdPx, T]), until it
// settles. `e` holds the hypothesis' residuals on entry, the camera's on return.
template <class Fit>
Status refit_on_inliers(Camera& cam, const std::vector<Correspondence>& pts, std::vector<double>& e, double& T,
                        FitReport& sub, Fit fit)
{
    for (int round = 0; round < 6; ++round) {
        std::vector<Correspondence> subset;
        std::vector<double> ein;
        for (size_t i = 0; i < pts.size(); ++i)
            if (e[i] < T)
                subset.push_back(pts[i]), ein.push_back(e[i]);
        if (subset.size() < 12)
            return Status::Error("only " + std::to_string(subset.size()) + " of " + std::to_string(pts.size()) +
                                 " sampled pixels agree on one camera (within " + fmt("%.3g", T) + " px)");
        sub = FitReport{};
        if (Status s = fit(cam, subset, sub); !s)
            return s;
        residuals(cam, pts, e);
        std::vector<double> now;
        for (size_t i = 0; i < pts.size(); ++i)
            if (e[i] < T)
                now.push_back(e[i]);
        const double Tn = std::clamp(4.0 * median_of(now), kMinInlierThresholdPx, T);
        if (round > 0 && Tn >= 0.9 * T) {
            T = Tn;
            break;
        }
        T = Tn;
    }
    return Status::OK();
}

// What msac_then_refit() found: the camera, every point's residual through it, the
// settled threshold, the last refit's report and the MSAC draws made.
struct Refit {
    Camera cam;
    std::vector<double> e;
    double T = 0;
    FitReport sub;
    int iters = 0;
};

// MSAC over minimal `m`-point samples (solve_fn, resid), then refit_on_inliers() with `fit`.
template <class Solve, class Resid, class Fit>
Status msac_then_refit(const std::vector<Correspondence>& points, size_t m, Solve solve_fn, Resid resid,
                       const char* what, Fit fit, Refit& out)
{
    std::vector<double>& e = out.e;
    double& T = out.T;
    if (points.size() < 12)
        return Status::Error(std::string("too few foreground pixels to fit ") + what + " (" +
                             std::to_string(points.size()) + ", need 12)");
    const Centred cp = centre_median(points);
    double h[12];
    size_t inl = 0;
    out.iters = msac(cp.pts, m, solve_fn, resid, kRansacThresholdPx, h, inl);
    if (inl < 12)
        return Status::Error(std::string("no ") + what + " puts more than " + std::to_string(inl) + " of " +
                             std::to_string(points.size()) + " sampled pixels within " +
                             fmt("%g", kRansacThresholdPx) + " px of where they are seen");
    e.resize(points.size());
    for (size_t i = 0; i < points.size(); ++i)
        e[i] = resid(h, cp.pts[i]);
    T = kRansacThresholdPx;
    return refit_on_inliers(out.cam, points, e, T, out.sub, fit);
}

void finish_report(const std::vector<double>& e, double T, int iterations, FitReport& rep)
{
    rep.inliers.points = e.size();
    rep.inliers.threshold_px = T;
    rep.inliers.iterations = iterations;
    rep.inliers.inliers = 0;
    double sum = 0, mx = 0;
    for (double d : e)
        if (d < T)
            ++rep.inliers.inliers, sum += d, mx = std::max(mx, d);
    rep.mean_px = rep.inliers.inliers ? sum / double(rep.inliers.inliers) : -1;
    rep.max_px = rep.inliers.inliers ? mx : -1;
    rep.notes.push_back("robust fit: " + std::to_string(rep.inliers.inliers) + " of " + std::to_string(e.size()) +
                        " samples within " + fmt("%.3g", T) + " px after " + std::to_string(iterations) +
                        " MSAC draws");
}

}  // namespace

Status camera_from_exr_matrices(Camera& cam, const double w2c_in[16], const double w2ndc_in[16], int dw, int dh,
                                const std::vector<Correspondence>* samples, std::vector<std::string>& notes)
{
    if (dw <= 0 || dh <= 0)
        return Status::Error("empty display window");
    Mat4d W, N;
    for (int i = 0; i < 16; ++i) {
        W[size_t(i)] = w2c_in[i];
        N[size_t(i)] = w2ndc_in[i];
        if (!std::isfinite(W[size_t(i)]) || !std::isfinite(N[size_t(i)]))
            return Status::Error("worldToCamera / worldToNDC hold non-finite values");
    }
    // Imath matrices act on row vectors (p' = p·M); ssdo's on column vectors: transpose once.
    const Mat4d Wc = transpose(W), Nc = transpose(N);
    Mat4d Wc_inv;
    if (!mat4_inverse(Wc, Wc_inv))
        return Status::Error("worldToCamera is singular");
    // Column-vector camToNDC: (xh, yh, zh, w) = C · (x, y, z, 1) in the file's camera space.
    const Mat4d C = mat4_mul(Nc, Wc_inv);
    auto c = [&](int r, int col) { return C[size_t(r * 4 + col)]; };
    // Tolerances: the matrices are usually float (M44f), so the product carries ~1e-7
    // relative error, amplified by the camera's distance from the origin (length units).
    const double tW = std::sqrt(Wc[3] * Wc[3] + Wc[7] * Wc[7] + Wc[11] * Wc[11]);
    const double rot_scale = std::sqrt(Wc[0] * Wc[0] + Wc[1] * Wc[1] + Wc[2] * Wc[2]);
    const double L = std::max(1.0, tW / std::max(rot_scale, 1e-300));
    const double rel = 1e-4, len = 1e-4 * L;
    const double k = c(3, 2), m = c(3, 3);
    const bool persp = std::fabs(m) <= len * std::fabs(k) && std::fabs(c(3, 0)) <= rel * std::fabs(k) &&
                       std::fabs(c(3, 1)) <= rel * std::fabs(k) && k != 0;
    const bool ortho = !persp && m != 0 && std::fabs(k) * L <= rel * std::fabs(m) &&
                       std::fabs(c(3, 0)) * L <= rel * std::fabs(m) && std::fabs(c(3, 1)) * L <= rel * std::fabs(m);
    if (!persp && !ortho)
        return Status::Error("worldToNDC is neither a pinhole nor an orthographic projection of worldToCamera's "
                             "camera space (camToNDC w row = " +
                             fmt("%.6g", c(3, 0)) + " " + fmt("%.6g", c(3, 1)) + " " + fmt("%.6g", k) + " " +
                             fmt("%.6g", m) + ")");
    const double s = persp ? k : m;
    const double a = c(0, 0) / s, b = c(0, 1) / s, cz = c(0, 2) / s, d = c(0, 3) / s;
    const double ex = c(1, 0) / s, e = c(1, 1) / s, ez = c(1, 2) / s, g = c(1, 3) / s;
    if (!(a != 0 && e != 0 && std::isfinite(a) && std::isfinite(e)))
        return Status::Error("worldToNDC has a zero or non-finite scale");
    if (std::fabs(b) > rel * std::fabs(a) || std::fabs(ex) > rel * std::fabs(e))
        return Status::Error("worldToNDC has skew or rotated pixel axes (not supported)");
    // Camera-space z of a visible sample, in the file's camera frame.
    auto file_z = [&](const Correspondence& p) {
        return Wc[8] * p.X[0] + Wc[9] * p.X[1] + Wc[10] * p.X[2] + Wc[11];
    };
    double sx = 1, sy = 1, sz = -1;
    cam.width = dw;
    cam.height = dh;
    if (persp) {
        if (std::fabs(d) > len * std::fabs(a) || std::fabs(g) > len * std::fabs(e))
            return Status::Error("worldToNDC's centre of projection is not worldToCamera's origin");
        // ndc.x = a·x/z + cz, ndc.y = e·y/z + ez. With +x right in the file (the OpenEXR
        // convention), a > 0 means +z is forward: ssdo's −z forward is then z negated.
        sx = 1;
        sz = a > 0 ? -1 : 1;
        if (samples && !samples->empty()) {
            // The projection alone cannot tell a point from its mirror through the camera
            // centre; visible samples can.
            size_t front = 0;
            for (const auto& p : *samples)
                front += sz * file_z(p) < 0 ? 1 : 0;
            if (2 * front < samples->size()) {
                sx = -1;
                sz = -sz;
                notes.push_back("worldToCamera's +x points left (the visible positions are behind the camera "
                                "otherwise); axes flipped accordingly");
            }
        }
        sy = e * sz > 0 ? 1 : -1;
        cam.projection = Camera::Projection::Perspective;
        cam.fx = dw * std::fabs(a);
        cam.fy = dh * std::fabs(e);
        cam.cx = dw * cz;
        cam.cy = dh * ez;
    } else {
        if (std::fabs(cz) > rel * std::fabs(a) || std::fabs(ez) > rel * std::fabs(e))
            return Status::Error("worldToNDC is orthographic but not along worldToCamera's z axis");
        sx = a > 0 ? 1 : -1;
        sy = e < 0 ? 1 : -1;
        sz = -1;
        if (samples && !samples->empty()) {
            size_t front = 0;
            for (const auto& p : *samples)
                front += sz * file_z(p) < 0 ? 1 : 0;
            if (2 * front < samples->size())
                sz = 1;
        }
        cam.projection = Camera::Projection::Orthographic;
        cam.fx = dw * std::fabs(a);
        cam.fy = dh * std::fabs(e);
        cam.cx = dw * d;
        cam.cy = dh * g;
    }
    if (sx != 1 || sy != 1 || sz != -1) {
        std::string axes;
        if (sx != 1)
            axes += " x";
        if (sy != 1)
            axes += " y";
        if (sz != -1)
            axes += " z kept";
        notes.push_back(std::string("worldToCamera is not in the OpenEXR convention (+x right, +y up, +z forward): "
                                    "adjusted axes:") +
                        axes);
    }
    const double S[3] = {sx, sy, sz};
    Mat4d M = Wc;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 4; ++j)
            M[size_t(i * 4 + j)] *= S[i];
    cam.world_to_camera = M;
    // A rigid transform (maybe uniformly scaled) keeps normals correct by its linear part.
    double maxdev = 0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            double dot = 0;
            for (int kk = 0; kk < 3; ++kk)
                dot += M[size_t(i * 4 + kk)] * M[size_t(j * 4 + kk)];
            maxdev = std::max(maxdev, std::fabs(dot - (i == j ? rot_scale * rot_scale : 0.0)));
        }
    if (maxdev > 1e-3 * rot_scale * rot_scale)
        notes.push_back("worldToCamera is not rigid (shear or non-uniform scale): normals may be skewed");
    return cam.validate();
}

Status fit_pinhole(Camera& cam, const std::vector<Correspondence>& points, int dw, int dh, FitReport& rep)
{
    Centred cp = centre(points);
    Pinhole init;
    Status s = dlt(cp, init, rep.notes);
    if (!s)
        return s;
    Pinhole a = init;
    refine(a, cp.pts, Model::ZeroSkew);
    double amax = 0, amean = mean_error(a, cp.pts, &amax);
    Pinhole b = a;
    b.fx = b.fy = 0.5 * (a.fx + a.fy);
    refine(b, cp.pts, Model::Square);
    double bmax = 0, bmean = mean_error(b, cp.pts, &bmax);
    // Square pixels are the norm; take them unless they cost visibly more than free aspect.
    const bool square = bmean <= amean + std::max(0.01, 0.1 * amean);
    const Pinhole& best = square ? b : a;
    rep.mean_px = square ? bmean : amean;
    rep.max_px = square ? bmax : amax;
    rep.model = square ? "pinhole, square pixels, zero skew" : "pinhole, zero skew";
    rep.notes.push_back("zero-skew fit " + fmt("%.4g", amean) + " px mean; square-pixel fit " + fmt("%.4g", bmean) +
                        " px mean");
    if (!(best.fx > 0 && best.fy > 0))
        return Status::Error("the fitted camera has a non-positive focal length");
    to_camera(best, cp.c, dw, dh, cam);
    return cam.validate();
}

Status fit_orthographic(Camera& cam, const std::vector<Correspondence>& points, int dw, int dh, FitReport& rep,
                        double fixed_scale)
{
    if (points.size() < 8)
        return Status::Error("too few foreground pixels to fit an orthographic camera (" +
                             std::to_string(points.size()) + ")");
    const Centred cp = centre(points);
    // u = a·X + a0, v = b·X + b0 over centred X: two independent 4-unknown least squares.
    std::vector<double> ata(16, 0.0), atu(4, 0.0), atv(4, 0.0);
    for (const auto& p : cp.pts) {
        const double r[4] = {p.X[0], p.X[1], p.X[2], 1.0};
        for (int i = 0; i < 4; ++i) {
            for (int j = 0; j < 4; ++j)
                ata[size_t(i * 4 + j)] += r[i] * r[j];
            atu[size_t(i)] += r[i] * p.u;
            atv[size_t(i)] += r[i] * p.v;
        }
    }
    std::vector<double> a, b;
    if (!solve(ata, atu, 4, a) || !solve(ata, atv, 4, b))
        return Status::Error("the world positions are degenerate (all on a line or a point): no orthographic fit");
    // u = cx + sx·(r1·X + t1), v = cy − sy·(r2·X + t2): a = sx·r1, b = −sy·r2.
    double r1[3] = {a[0], a[1], a[2]}, r2[3] = {-b[0], -b[1], -b[2]};
    const double sx = std::sqrt(r1[0] * r1[0] + r1[1] * r1[1] + r1[2] * r1[2]);
    const double sy = std::sqrt(r2[0] * r2[0] + r2[1] * r2[1] + r2[2] * r2[2]);
    if (!(sx > 0 && sy > 0))
        return Status::Error("the orthographic fit has a zero scale");
    for (int k = 0; k < 3; ++k)
        r1[k] /= sx, r2[k] /= sy;
    const double skew = r1[0] * r2[0] + r1[1] * r2[1] + r1[2] * r2[2];
    if (std::fabs(skew) > 1e-3)
        rep.notes.push_back("orthographic fit: image axes are not perpendicular in the world (cos " +
                            fmt("%.3g", skew) + ")");
    for (int k = 0; k < 3; ++k)
        r2[k] -= skew * r1[k];
    const double n2 = std::sqrt(r2[0] * r2[0] + r2[1] * r2[1] + r2[2] * r2[2]);
    for (double& v : r2)
        v /= n2;
    // Right-handed camera frame: z = x × y points back towards the viewer (−z forward).
    const double r3[3] = {r1[1] * r2[2] - r1[2] * r2[1], r1[2] * r2[0] - r1[0] * r2[2], r1[0] * r2[1] - r1[1] * r2[0]};
    double fx = sx, fy = sy;
    if (fixed_scale > 0) {
        fx = fy = fixed_scale;
    } else if (std::fabs(sx - sy) <= 1e-4 * std::max(sx, sy)) {
        fx = fy = 0.5 * (sx + sy);  // square pixels, as every renderer writes them
    }
    const double cx = 0.5 * dw, cy = 0.5 * dh;
    // Translation: u at the centroid is a[3] = cx + fx·t1 (the centred X is 0 there).
    const double t1 = (a[3] - cx) / fx, t2 = -(b[3] - cy) / fy;
    double zmax = -1e300, extent = 0;
    for (const auto& p : cp.pts) {
        zmax = std::max(zmax, r3[0] * p.X[0] + r3[1] * p.X[1] + r3[2] * p.X[2]);
        extent = std::max(extent, std::sqrt(p.X[0] * p.X[0] + p.X[1] * p.X[1] + p.X[2] * p.X[2]));
    }
    const double t3 = -zmax - std::max(2.0 * extent, 1e-6);
    Camera c;
    c.projection = Camera::Projection::Orthographic;
    c.width = dw, c.height = dh;
    c.fx = fx, c.fy = fy, c.cx = cx, c.cy = cy;
    Mat4d M = mat4_identity();
    const double* rows[3] = {r1, r2, r3};
    const double t[3] = {t1, t2, t3};
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j)
            M[size_t(i * 4 + j)] = rows[i][j];
        M[size_t(i * 4 + 3)] = t[i] - (rows[i][0] * cp.c[0] + rows[i][1] * cp.c[1] + rows[i][2] * cp.c[2]);
    }
    c.world_to_camera = M;
    reprojection_error(c, points, rep.mean_px, rep.max_px);
    rep.model = fx == fy ? "orthographic, square pixels" : "orthographic";
    if (Status s = c.validate(); !s)
        return s;
    cam = c;
    return Status::OK();
}

Status fit_pose(Camera& cam, const std::vector<Correspondence>& points, FitReport& rep)
{
    Centred cp = centre(points);
    Pinhole init;
    Status s = dlt(cp, init, rep.notes);
    if (!s)
        return s;
    Pinhole m = init;
    m.fx = cam.fx, m.fy = cam.fy, m.cx = cam.cx, m.cy = cam.cy;
    refine(m, cp.pts, Model::PoseOnly);
    rep.mean_px = mean_error(m, cp.pts, &rep.max_px);
    rep.model = "given intrinsics, fitted pose";
    const int w = cam.width, h = cam.height;
    to_camera(m, cp.c, w, h, cam);
    return cam.validate();
}

double reprojection_distance(const Camera& cam, const double X[3], double pu, double pv)
{
    const Mat4d& M = cam.world_to_camera;
    double q[3];
    for (int i = 0; i < 3; ++i)
        q[i] = M[size_t(i * 4)] * X[0] + M[size_t(i * 4 + 1)] * X[1] + M[size_t(i * 4 + 2)] * X[2] +
               M[size_t(i * 4 + 3)];
    double u, v;
    if (cam.projection == Camera::Projection::Perspective) {
        const double z = -q[2];
        if (!(z > 0))
            return -1;
        u = cam.cx + cam.fx * q[0] / z;
        v = cam.cy - cam.fy * q[1] / z;
    } else {
        u = cam.cx + cam.fx * q[0];
        v = cam.cy - cam.fy * q[1];
    }
    return pixel_distance(u - pu, v - pv);
}

void reprojection_error(const Camera& cam, const std::vector<Correspondence>& points, double& mean_px,
                        double& max_px, std::size_t* behind)
{
    double s = 0, mx = 0;
    size_t n = 0, b = 0;
    for (const auto& p : points) {
        const double e = reprojection_distance(cam, p.X, p.u, p.v);
        if (e < 0) {
            ++b;
            continue;
        }
        s += e, mx = std::max(mx, e), ++n;
    }
    mean_px = n ? s / double(n) : -1;
    max_px = n ? mx : -1;
    if (behind)
        *behind = b;
}

}  // namespace io
}  // namespace ssdo

namespace ssdo {
namespace io {

Status fit_pinhole_robust(Camera& cam, const std::vector<Correspondence>& points, int dw, int dh, FitReport& rep)
{
    Refit rf;
    if (Status s = msac_then_refit(
            points, 6, solve_projective, residual_projective, "a pinhole camera",
            [&](Camera& out, const std::vector<Correspondence>& p, FitReport& r) { return fit_pinhole(out, p, dw, dh, r); },
            rf);
        !s)
        return s;
    Camera& c = rf.cam;
    std::vector<double>& e = rf.e;
    const double T = rf.T;
    // Cauchy-weighted refinement (scale T/2) over the points within 3T: the inliers'
    // borderline residuals pull less than a plain least-squares refit lets them.
    std::vector<Correspondence> near;
    for (size_t i = 0; i < points.size(); ++i)
        if (e[i] < 3 * T)
            near.push_back(points[i]);
    Centred cn = centre(near);
    Pinhole m = from_camera(c, cn.c);
    const Model model = c.fx == c.fy ? Model::Square : Model::ZeroSkew;
    std::vector<double> wts(near.size()), en;
    for (int k = 0; k < 3; ++k) {
        Camera ck;
        to_camera(m, cn.c, dw, dh, ck);
        residuals(ck, near, en);
        const double sc = 0.5 * T;
        for (size_t i = 0; i < near.size(); ++i)
            wts[i] = std::isfinite(en[i]) ? 1.0 / (1.0 + (en[i] / sc) * (en[i] / sc)) : 0.0;
        refine(m, cn.pts, model, 50, &wts);
    }
    if (!(m.fx > 0 && m.fy > 0))
        return Status::Error("the fitted camera has a non-positive focal length");
    to_camera(m, cn.c, dw, dh, c);
    if (Status s = c.validate(); !s)
        return s;
    residuals(c, points, e);
    rep.model = rf.sub.model;
    rep.notes = rf.sub.notes;
    finish_report(e, T, rf.iters, rep);
    cam = c;
    return Status::OK();
}

Status fit_orthographic_robust(Camera& cam, const std::vector<Correspondence>& points, int dw, int dh,
                               FitReport& rep)
{
    Refit rf;
    if (Status s = msac_then_refit(
            points, 4, solve_affine, residual_affine, "an orthographic camera",
            [&](Camera& out, const std::vector<Correspondence>& p, FitReport& r) {
                return fit_orthographic(out, p, dw, dh, r);
            },
            rf);
        !s)
        return s;
    rep.model = rf.sub.model;
    rep.notes = rf.sub.notes;
    finish_report(rf.e, rf.T, rf.iters, rep);
    cam = rf.cam;
    return Status::OK();
}

bool neighbour_consistent(const float* P, const std::uint8_t* fg, int W, int H, int x, int y)
{
    auto at = [&](int xx, int yy) { return P + 3 * (size_t(yy) * size_t(W) + size_t(xx)); };
    auto on = [&](int xx, int yy) { return xx >= 0 && yy >= 0 && xx < W && yy < H && fg[size_t(yy) * size_t(W) + size_t(xx)]; };
    auto dist = [](const float* a, const float* b) {
        const double d0 = double(a[0]) - b[0], d1 = double(a[1]) - b[1], d2 = double(a[2]) - b[2];
        return std::sqrt(d0 * d0 + d1 * d1 + d2 * d2);
    };
    double pairs[40];
    int np = 0;
    for (int yy = y - 2; yy <= y + 2; ++yy)
        for (int xx = x - 2; xx <= x + 2; ++xx) {
            if (!on(xx, yy))
                continue;
            const bool centre = xx == x && yy == y;
            if (xx + 1 <= x + 2 && on(xx + 1, yy) && !centre && !(xx + 1 == x && yy == y))
                pairs[np++] = dist(at(xx, yy), at(xx + 1, yy));
            if (yy + 1 <= y + 2 && on(xx, yy + 1) && !centre && !(xx == x && yy + 1 == y))
                pairs[np++] = dist(at(xx, yy), at(xx, yy + 1));
        }
    if (np < 6)
        return true;
    std::nth_element(pairs, pairs + np / 2, pairs + np);
    const float* p = at(x, y);
    const double lim = 4.0 * pairs[np / 2] +
                       1e-6 * (std::fabs(double(p[0])) + std::fabs(double(p[1])) + std::fabs(double(p[2])));
    int close = 0;
    for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
            if ((dx || dy) && on(x + dx, y + dy) && dist(p, at(x + dx, y + dy)) <= lim)
                ++close;
    return close >= 2;
}

std::vector<Correspondence> consistent_samples(const float* P, const std::uint8_t* fg, int W, int H, int ox, int oy,
                                               std::size_t target, std::size_t& rejected)
{
    std::vector<Correspondence> s;
    rejected = 0;
    const size_t npix = size_t(W) * size_t(H);
    size_t nfg = 0;
    for (size_t i = 0; i < npix; ++i)
        nfg += fg[i] ? 1 : 0;
    if (nfg == 0)
        return s;
    const size_t stride = std::max<size_t>(1, nfg / std::max<size_t>(1, target));
    size_t k = 0;
    for (size_t i = 0; i < npix; ++i) {
        if (!fg[i] || (k++ % stride) != 0)
            continue;
        const int x = int(i % size_t(W)), y = int(i / size_t(W));
        if (!neighbour_consistent(P, fg, W, H, x, y)) {
            ++rejected;
            continue;
        }
        Correspondence c;
        for (int j = 0; j < 3; ++j)
            c.X[j] = P[3 * i + size_t(j)];
        c.u = ox + x + 0.5;
        c.v = oy + y + 0.5;
        s.push_back(c);
    }
    return s;
}

}  // namespace io
}  // namespace ssdo
