#include "analysis/sparc.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace ceac::analysis {

namespace {
constexpr double kUndefined = std::numeric_limits<double>::quiet_NaN();

/// e^{-2 pi i k / n}, k < n/2, computed directly (not by repeated multiplication, to keep the
/// rounding at 1e-16) and cached per size: a session reuses the same few sizes many times.
const std::vector<std::complex<double>>& twiddles(size_t n) {
  thread_local std::map<size_t, std::vector<std::complex<double>>> cache;
  auto& w = cache[n];
  if (w.empty() && n >= 2) {
    w.resize(n / 2);
    for (size_t k = 0; k < n / 2; ++k)
      w[k] = std::polar(1.0, -2.0 * M_PI * static_cast<double>(k) / static_cast<double>(n));
  }
  return w;
}

/// Radix-2 FFT of size n using the twiddle table of a size n * step transform.
void fft_with(std::complex<double>* a, size_t n, const std::vector<std::complex<double>>& w,
              size_t step) {
  for (size_t i = 1, j = 0; i < n; ++i) {
    size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  auto* d = reinterpret_cast<double*>(a);  // [re, im] pairs, as the standard guarantees
  for (size_t len = 2; len <= n; len <<= 1) {
    const size_t half = len / 2, stride = step * (n / len);
    for (size_t i = 0; i < n; i += len)
      for (size_t k = 0; k < half; ++k) {
        const double wr = w[k * stride].real(), wi = w[k * stride].imag();
        double* u = d + 2 * (i + k);
        double* v = d + 2 * (i + k + half);
        // Plain arithmetic: std::complex's operator* carries NaN/inf recovery we do not need.
        const double vr = v[0] * wr - v[1] * wi, vi = v[0] * wi + v[1] * wr;
        v[0] = u[0] - vr;
        v[1] = u[1] - vi;
        u[0] += vr;
        u[1] += vi;
      }
  }
}
}  // namespace

void fft_radix2(std::vector<std::complex<double>>& a) {
  if (a.size() >= 2) fft_with(a.data(), a.size(), twiddles(a.size()), 1);
}

size_t sparc_nfft(size_t n, int pad_level) {
  const int bits = n <= 1 ? 0 : static_cast<int>(std::ceil(std::log2(static_cast<double>(n))));
  return size_t{1} << (bits + pad_level);
}

namespace {
/// |FFT| of the real `x` zero-padded to nfft, bins 0..last_bin (<= nfft/2): one complex FFT of
/// half the size on the even/odd samples packed as re/im, then the usual split.
std::vector<double> magnitude(const std::vector<double>& x, size_t nfft, size_t last_bin) {
  const size_t m = nfft / 2;
  std::vector<std::complex<double>> z(m, 0.0);
  for (size_t i = 0; i < x.size(); ++i)
    z[i / 2] += (i % 2 == 0) ? std::complex<double>(x[i], 0.0) : std::complex<double>(0.0, x[i]);
  const auto& w = twiddles(nfft);
  fft_with(z.data(), m, w, 2);
  std::vector<double> mag(std::min(last_bin, m) + 1);
  for (size_t k = 0; k < mag.size(); ++k) {
    const std::complex<double> zk = z[k % m], zc = std::conj(z[(m - k) % m]);
    const std::complex<double> even = 0.5 * (zk + zc);
    const std::complex<double> odd = std::complex<double>(0.0, -0.5) * (zk - zc);
    const std::complex<double> wk = k < m ? w[k] : std::complex<double>(-1.0, 0.0);
    mag[k] = std::abs(even + wk * odd);
  }
  return mag;
}
}  // namespace

double sparc(const std::vector<double>& speed, double fs_hz, const SparcParams& p) {
  // Undefined (NaN, reported null) for no movement at all, as in the reference (0 / 0).
  if (speed.empty()) return kUndefined;
  const size_t nfft = sparc_nfft(speed.size(), p.pad_level);
  // The reference normalises by the maximum over the whole (two-sided) spectrum; for a real
  // signal that maximum lies in bins 0..nfft/2.
  auto mag = magnitude(speed, nfft, nfft / 2);
  const double peak = *std::max_element(mag.begin(), mag.end());
  if (!(peak > 0)) return kUndefined;
  const double df = fs_hz / static_cast<double>(nfft);
  // f = arange(0, fs, fs/nfft); keep f <= fc.
  size_t n_sel = 0;
  while (n_sel < nfft && static_cast<double>(n_sel) * df <= p.cutoff_hz) ++n_sel;
  // fc above Nyquist: bins beyond nfft/2 mirror the lower half (real input).
  for (size_t k = mag.size(); k < n_sel; ++k) mag.push_back(mag[nfft - k]);
  size_t first = n_sel, last = 0;
  for (size_t k = 0; k < n_sel; ++k)
    if (mag[k] / peak >= p.amp_threshold) {
      first = std::min(first, k);
      last = k;
    }
  if (first >= last) return 0.0;
  const double band = static_cast<double>(last - first) * df;
  double arc = 0.0;
  for (size_t k = first; k < last; ++k) {
    const double dfn = df / band;
    const double dm = (mag[k + 1] - mag[k]) / peak;
    arc += std::sqrt(dfn * dfn + dm * dm);
  }
  return -arc;
}

double sparc_paper(const std::vector<double>& speed, double fs_hz, const SparcPaperParams& p) {
  if (speed.size() < 2) return kUndefined;
  double mean = 0.0;
  for (double v : speed) mean += v;
  mean /= static_cast<double>(speed.size());
  std::vector<double> v(speed.size());
  double energy = 0.0;
  for (size_t i = 0; i < v.size(); ++i) {
    v[i] = speed[i] - mean;
    energy += v[i] * v[i];
  }
  if (!(energy > 0)) return kUndefined;
  const double scale = 1.0 / std::sqrt(energy);
  for (double& x : v) x *= scale;
  const size_t nfft = sparc_nfft(v.size(), p.pad_level);
  const auto mag = magnitude(v, nfft, nfft / 2);  // up to Nyquist
  const double dw = 2.0 * M_PI * fs_hz / static_cast<double>(nfft);
  size_t first = 0;
  while (first < mag.size() && static_cast<double>(first) * dw < p.low_rad_s) ++first;
  if (first >= mag.size()) return 0.0;
  const double peak = *std::max_element(mag.begin() + first, mag.end());
  if (!(peak > 0)) return 0.0;
  // dB relative to the peak, floored at -300 dB so an exact spectral zero stays finite.
  auto db = [&](size_t k) { return 20.0 * std::log10(std::max(mag[k] / peak, 1e-15)); };
  size_t last = first;
  for (size_t k = first; k < mag.size(); ++k)
    if (db(k) >= p.cutoff_db) last = k;
  double arc = 0.0;
  double prev = db(first);
  for (size_t k = first + 1; k <= last; ++k) {
    const double cur = db(k);
    arc += std::sqrt(dw * dw + (cur - prev) * (cur - prev));
    prev = cur;
  }
  return -arc;
}

}  // namespace ceac::analysis
