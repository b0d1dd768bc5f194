#!/usr/bin/env python3
"""Independent reference numbers for tests/analysis (writes reference_data.hpp).

SciPy is not available on the build machine, so this script re-implements, in plain Python
(no numpy), exactly what the SciPy functions used by the paper do:

* scipy.signal.butter(N, Wn) (digital low-pass): buttap poles p_m = -exp(i*pi*m/(2N)),
  m = -N+1, -N+3, ..., N-1; pre-warping warped = 2*fs*tan(pi*Wn/fs) with fs = 2; lp2lp_zpk;
  bilinear_zpk (z = (2fs+p)/(2fs-p), N zeros at -1, k = warped^N * real(1/prod(2fs-p)));
  zpk2tf (numpy.poly).
* scipy.signal.lfilter_zi: solve (I - companion(a).T) zi = b[1:] - a[1:]*b[0].
* scipy.signal.lfilter: direct form II transposed.
* scipy.signal.filtfilt(b, a, x) defaults: padtype='odd', padlen=3*max(len(a),len(b)),
  odd_ext, forward pass with zi*x_ext[0], backward pass with zi*y[-1], trim.
* Balasubramanian et al. 2015 `sparc` (their published Python): plain DFT instead of FFT.
* sparc_paper: our documented reading of the paper's variant (docs/analysis.md), plain DFT.
* scipy.stats.ttest_ind(a, b, equal_var=False): Welch t, Welch-Satterthwaite df, two-sided p
  from the Student t CDF via the regularised incomplete beta (Lentz continued fraction).

The C++ implementation is written separately (experiment/analysis); agreement of the two is the
test. Run: python3 tests/analysis/make_reference.py > tests/analysis/reference_data.hpp
"""
import cmath
import math


def butter(order, wn):
    poles = [-cmath.exp(1j * math.pi * m / (2 * order)) for m in range(-order + 1, order, 2)]
    fs = 2.0
    warped = 2 * fs * math.tan(math.pi * wn / fs)
    k = warped ** order
    poles = [p * warped for p in poles]
    fs2 = 2 * fs
    zp = [(fs2 + p) / (fs2 - p) for p in poles]
    den = 1
    for p in poles:
        den *= fs2 - p
    k *= (1 / den).real

    def poly(roots):
        c = [1 + 0j]
        for r in roots:
            c = c + [0j]
            for i in range(len(c) - 1, 0, -1):
                c[i] -= r * c[i - 1]
        return c

    b = [k * c.real for c in poly([-1] * order)]
    a = [c.real for c in poly(zp)]
    return b, a


def solve(m, v):
    n = len(v)
    aug = [row[:] + [v[i]] for i, row in enumerate(m)]
    for c in range(n):
        piv = max(range(c, n), key=lambda r: abs(aug[r][c]))
        aug[c], aug[piv] = aug[piv], aug[c]
        for r in range(c + 1, n):
            f = aug[r][c] / aug[c][c]
            for k in range(c, n + 1):
                aug[r][k] -= f * aug[c][k]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        x[r] = (aug[r][n] - sum(aug[r][k] * x[k] for k in range(r + 1, n))) / aug[r][r]
    return x


def lfilter_zi(b, a):
    n = len(a)
    m = [[(1.0 if i == j else 0.0) for j in range(n - 1)] for i in range(n - 1)]
    for i in range(n - 1):
        m[i][0] += a[i + 1]
        if i + 1 < n - 1:
            m[i][i + 1] -= 1.0
    return solve(m, [b[i + 1] - a[i + 1] * b[0] for i in range(n - 1)])


def lfilter(b, a, x, zi):
    n = len(a)
    z = list(zi)
    y = []
    for xi in x:
        yi = b[0] * xi + z[0]
        for j in range(n - 2):
            z[j] = b[j + 1] * xi + z[j + 1] - a[j + 1] * yi
        z[n - 2] = b[n - 1] * xi - a[n - 1] * yi
        y.append(yi)
    return y


def filtfilt(b, a, x):
    pad = 3 * max(len(a), len(b))
    ext = [2 * x[0] - x[i] for i in range(pad, 0, -1)] + list(x) + \
          [2 * x[-1] - x[-i] for i in range(2, pad + 2)]
    zi = lfilter_zi(b, a)
    y = lfilter(b, a, ext, [z * ext[0] for z in zi])
    y = lfilter(b, a, y[::-1], [z * y[-1] for z in zi])[::-1]
    return y[pad:-pad]


def sparc(v, fs, padlevel=4, fc=10.0, amp_th=0.05):
    nfft = int(2 ** (math.ceil(math.log2(len(v))) + padlevel))
    mags = []
    for k in range(nfft // 2 + 1):
        s = sum(v[n] * cmath.exp(-2j * math.pi * k * n / nfft) for n in range(len(v)))
        mags.append(abs(s))
    peak = max(mags)
    f = [k * fs / nfft for k in range(len(mags))]
    sel = [k for k in range(len(mags)) if f[k] <= fc]
    inx = [k for k in sel if mags[k] / peak >= amp_th]
    band = list(range(inx[0], inx[-1] + 1))
    width = f[band[-1]] - f[band[0]]
    return -sum(math.sqrt(((f[band[i + 1]] - f[band[i]]) / width) ** 2 +
                          ((mags[band[i + 1]] - mags[band[i]]) / peak) ** 2)
                for i in range(len(band) - 1))


def sparc_paper(v, fs, padlevel=4, low=0.1, cutoff_db=-40.0):
    """The reading of the paper's variant documented in docs/analysis.md (sparc_paper)."""
    m = sum(v) / len(v)
    v = [x - m for x in v]
    e = math.sqrt(sum(x * x for x in v))
    v = [x / e for x in v]
    nfft = int(2 ** (math.ceil(math.log2(len(v))) + padlevel))
    dw = 2 * math.pi * fs / nfft
    mags = [abs(sum(v[n] * cmath.exp(-2j * math.pi * k * n / nfft) for n in range(len(v))))
            for k in range(nfft // 2 + 1)]
    first = next(k for k in range(len(mags)) if k * dw >= low)
    peak = max(mags[first:])
    db = [20 * math.log10(max(x / peak, 1e-15)) for x in mags]
    last = max(k for k in range(first, len(mags)) if db[k] >= cutoff_db)
    return -sum(math.sqrt(dw * dw + (db[k + 1] - db[k]) ** 2) for k in range(first, last))


def betacf(a, b, x):
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1)
    d = 1 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 10000):
        m2 = 2 * m
        aa = m * (b - m) * x / ((a + m2 - 1) * (a + m2))
        d = 1 + aa * d
        d = 1 / (d if abs(d) > tiny else tiny)
        c = 1 + aa / c
        c = c if abs(c) > tiny else tiny
        h *= d * c
        aa = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1))
        d = 1 + aa * d
        d = 1 / (d if abs(d) > tiny else tiny)
        c = 1 + aa / c
        c = c if abs(c) > tiny else tiny
        delta = d * c
        h *= delta
        if abs(delta - 1) < 1e-16:
            break
    return h


def betainc(a, b, x):
    if x <= 0 or x >= 1:
        return 0.0 if x <= 0 else 1.0
    lbt = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log(1 - x)
    if x < (a + 1) / (a + b + 2):
        return math.exp(lbt) * betacf(a, b, x) / a
    return 1 - math.exp(lbt) * betacf(b, a, 1 - x) / b


def welch(a, b):
    ma, mb = sum(a) / len(a), sum(b) / len(b)
    va = sum((x - ma) ** 2 for x in a) / (len(a) - 1) / len(a)
    vb = sum((x - mb) ** 2 for x in b) / (len(b) - 1) / len(b)
    t = (ma - mb) / math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    p = betainc(df / 2, 0.5, df / (df + t * t))  # two-sided: I_{df/(df+t^2)}(df/2, 1/2)
    return t, df, p


def signal(fs, n):
    # A slow movement, a 12 Hz tremor-like component the filter must remove, a ramp and a step.
    return [math.sin(2 * math.pi * 0.7 * i / fs) + 0.3 * math.sin(2 * math.pi * 12.0 * i / fs)
            + 0.01 * i + (0.5 if i > n // 2 else 0.0) for i in range(n)]


def arr(name, values):
    body = ",\n    ".join(", ".join("%.17g" % v for v in values[i:i + 4])
                          for i in range(0, len(values), 4))
    return "inline const std::vector<double> %s = {\n    %s};\n" % (name, body)


def main():
    out = ["// Generated by tests/analysis/make_reference.py -- do not edit.",
           "#pragma once", "#include <vector>", "namespace ref {"]
    for fs, n in ((60.0, 240), (100.0, 50), (90.0, 14)):
        tag = "%d" % fs
        b, a = butter(3, 5.0 / (fs / 2))
        x = signal(fs, n)
        out += [arr("butter_b_%s" % tag, b), arr("butter_a_%s" % tag, a),
                arr("zi_%s" % tag, lfilter_zi(b, a)),
                arr("input_%s" % tag, x), arr("filtfilt_%s" % tag, filtfilt(b, a, x))]
    g = [math.exp(-5 * (-1 + i / 100.0) ** 2) for i in range(201)]
    out.append("inline const double sparc_gaussian_100hz = %.17g;" % sparc(g, 100.0))
    tremor = [g[i] + 0.05 * math.sin(2 * math.pi * 8.0 * i / 100.0) for i in range(len(g))]
    out.append("inline const double sparc_paper_gaussian_100hz = %.17g;" % sparc_paper(g, 100.0))
    out.append("inline const double sparc_paper_tremor_100hz = %.17g;" % sparc_paper(tremor, 100.0))
    for name, (a, b) in {"welch_doc": ([1, 2, 3, 4, 5], [2, 4, 6, 8, 10]),
                         "welch_uneven": ([20.1, 22.3, 19.8, 25.0, 21.7, 23.9, 18.4],
                                          [26.5, 27.9, 24.1, 30.2, 25.8])}.items():
        t, df, p = welch(a, b)
        out.append("inline const double %s_t = %.17g, %s_df = %.17g, %s_p = %.17g;" %
                   (name, t, name, df, name, p))
    out.append("}  // namespace ref")
    print("\n".join(out))


if __name__ == "__main__":
    main()
