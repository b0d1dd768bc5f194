#include "analysis/filter.hpp"

#include <cmath>
#include <complex>
#include <string>

namespace ceac::analysis {

namespace {
using cd = std::complex<double>;

/// Coefficients of prod (x - r_i), highest power first, as numpy.poly.
std::vector<cd> poly(const std::vector<cd>& roots) {
  std::vector<cd> c{1.0};
  for (const cd& r : roots) {
    c.push_back(0.0);
    for (size_t i = c.size() - 1; i > 0; --i) c[i] -= r * c[i - 1];
  }
  return c;
}
}  // namespace

Iir butter_lowpass(int order, double wn) {
  if (order < 1) throw std::invalid_argument("Butterworth order must be >= 1");
  if (!(wn > 0.0 && wn < 1.0))
    throw std::invalid_argument("Butterworth cut-off " + std::to_string(wn) +
                                " (fraction of Nyquist) must lie in (0, 1): the sampling rate is "
                                "too low for the cut-off");
  // buttap: analog prototype poles p_m = -exp(i*pi*m/(2N)), m = -N+1, -N+3, ..., N-1; k = 1.
  std::vector<cd> poles;
  for (int m = -order + 1; m < order; m += 2)
    poles.push_back(-std::exp(cd(0.0, M_PI * m / (2.0 * order))));
  // Pre-warp with fs = 2 (SciPy's digital normalisation): warped = 2*fs*tan(pi*wn/fs).
  const double fs = 2.0;
  const double warped = 2.0 * fs * std::tan(M_PI * wn / fs);
  // lp2lp_zpk: scale poles, k *= warped^N (no zeros).
  double k = std::pow(warped, order);
  for (cd& p : poles) p *= warped;
  // bilinear_zpk: z = (2fs + p) / (2fs - p); zeros at -1; k *= real(1 / prod(2fs - p)).
  const double fs2 = 2.0 * fs;
  cd denom = 1.0;
  std::vector<cd> zpoles;
  for (const cd& p : poles) {
    zpoles.push_back((fs2 + p) / (fs2 - p));
    denom *= (fs2 - p);
  }
  k *= std::real(cd(1.0) / denom);
  const std::vector<cd> zzeros(order, cd(-1.0));
  const auto bz = poly(zzeros);
  const auto az = poly(zpoles);
  Iir f;
  for (const cd& c : bz) f.b.push_back(k * c.real());
  for (const cd& c : az) f.a.push_back(c.real());
  return f;
}

namespace {
// b and a padded to the same length and divided by a[0] (as SciPy's lfilter / lfilter_zi do).
Iir normalized(const Iir& f) {
  const size_t n = std::max(f.a.size(), f.b.size());
  Iir g = f;
  g.b.resize(n, 0.0);
  g.a.resize(n, 0.0);
  const double a0 = g.a[0];
  for (double& v : g.b) v /= a0;
  for (double& v : g.a) v /= a0;
  return g;
}
}  // namespace

std::vector<double> lfilter(const Iir& f, const std::vector<double>& x, std::vector<double> zi) {
  const Iir g = normalized(f);
  const std::vector<double>&b = g.b, &a = g.a;
  const size_t n = b.size();
  std::vector<double> z(n - 1, 0.0);
  for (size_t i = 0; i < zi.size() && i < z.size(); ++i) z[i] = zi[i];
  std::vector<double> y(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    const double xi = x[i];
    const double yi = b[0] * xi + (n > 1 ? z[0] : 0.0);
    for (size_t j = 0; j + 2 < n; ++j) z[j] = b[j + 1] * xi + z[j + 1] - a[j + 1] * yi;
    if (n > 1) z[n - 2] = b[n - 1] * xi - a[n - 1] * yi;
    y[i] = yi;
  }
  return y;
}

std::vector<double> lfilter_zi(const Iir& f) {
  // SciPy: zi = solve(I - companion(a).T, b[1:] - a[1:] * b[0]) after normalising a[0] = 1.
  const Iir g = normalized(f);
  const std::vector<double>&b = g.b, &a = g.a;
  const size_t m = b.size() - 1;
  if (m == 0) return {};
  // companion(a): first row -a[1:]/a[0], sub-diagonal ones. Its transpose: first column -a[1:],
  // super-diagonal ones. M = I - C^T.
  std::vector<std::vector<double>> M(m, std::vector<double>(m + 1, 0.0));
  for (size_t i = 0; i < m; ++i) {
    M[i][i] = 1.0;
    M[i][0] += a[i + 1];  // -(-a[i+1])
    if (i + 1 < m) M[i][i + 1] -= 1.0;
    M[i][m] = b[i + 1] - a[i + 1] * b[0];
  }
  // Gaussian elimination with partial pivoting (LAPACK gesv does the same, up to rounding).
  for (size_t c = 0; c < m; ++c) {
    size_t piv = c;
    for (size_t r = c + 1; r < m; ++r)
      if (std::fabs(M[r][c]) > std::fabs(M[piv][c])) piv = r;
    std::swap(M[c], M[piv]);
    for (size_t r = c + 1; r < m; ++r) {
      const double factor = M[r][c] / M[c][c];
      for (size_t k = c; k <= m; ++k) M[r][k] -= factor * M[c][k];
    }
  }
  std::vector<double> zi(m);
  for (size_t r = m; r-- > 0;) {
    double s = M[r][m];
    for (size_t k = r + 1; k < m; ++k) s -= M[r][k] * zi[k];
    zi[r] = s / M[r][r];
  }
  return zi;
}

size_t filtfilt_padlen(const Iir& f) { return 3 * std::max(f.a.size(), f.b.size()); }

std::vector<double> filtfilt(const Iir& f, const std::vector<double>& x) {
  const size_t pad = filtfilt_padlen(f);
  if (x.size() <= pad)
    throw std::invalid_argument("the filter needs more than " + std::to_string(pad) +
                                " samples, got " + std::to_string(x.size()));
  const size_t n = x.size();
  // odd_ext: 2*x[0] - x[pad..1], x, 2*x[-1] - x[-2..-pad-1].
  std::vector<double> ext;
  ext.reserve(n + 2 * pad);
  for (size_t i = pad; i >= 1; --i) ext.push_back(2.0 * x[0] - x[i]);
  ext.insert(ext.end(), x.begin(), x.end());
  for (size_t i = 2; i <= pad + 1; ++i) ext.push_back(2.0 * x[n - 1] - x[n - i]);
  const auto zi = lfilter_zi(f);
  std::vector<double> z(zi.size());
  for (size_t i = 0; i < zi.size(); ++i) z[i] = zi[i] * ext.front();
  auto y = lfilter(f, ext, z);
  const double y0 = y.back();
  std::vector<double> rev(y.rbegin(), y.rend());
  for (size_t i = 0; i < zi.size(); ++i) z[i] = zi[i] * y0;
  auto yb = lfilter(f, rev, z);
  std::vector<double> out(n);
  // Reverse back and trim the padding.
  for (size_t i = 0; i < n; ++i) out[i] = yb[yb.size() - 1 - (pad + i)];
  return out;
}

}  // namespace ceac::analysis
