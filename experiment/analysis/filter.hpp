#pragma once
// Zero-lag Butterworth low-pass exactly as SciPy does it: `scipy.signal.butter(N, Wn)` (digital,
// bilinear transform with pre-warping) and `scipy.signal.filtfilt(b, a, x)` with its defaults
// (odd extension of 3*max(len(a), len(b)) samples, initial conditions from `lfilter_zi`).
// The paper's numbers come from that SciPy pipeline, so matching it bit-for-bit-ish (1e-12) is what
// makes our metrics comparable with theirs.
#include <stdexcept>
#include <vector>

namespace ceac::analysis {

/// Transfer-function coefficients, a[0] == 1.
struct Iir {
  std::vector<double> b;  ///< numerator
  std::vector<double> a;  ///< denominator
};

/// `scipy.signal.butter(order, wn)` low-pass, wn = cut-off / Nyquist in (0, 1).
/// Throws std::invalid_argument if wn is outside (0, 1) or order < 1.
Iir butter_lowpass(int order, double wn);

/// `scipy.signal.lfilter(b, a, x, zi=zi)` (direct form II transposed); zi may be empty (zeros).
std::vector<double> lfilter(const Iir& f, const std::vector<double>& x,
                            std::vector<double> zi = {});

/// `scipy.signal.lfilter_zi(b, a)`: the steady-state state for a unit step input.
std::vector<double> lfilter_zi(const Iir& f);

/// Number of samples filtfilt pads on each side: 3 * max(len(a), len(b)).
size_t filtfilt_padlen(const Iir& f);

/// `scipy.signal.filtfilt(b, a, x)` with default arguments. Throws std::invalid_argument when
/// x.size() <= padlen (SciPy raises ValueError there too).
std::vector<double> filtfilt(const Iir& f, const std::vector<double>& x);

}  // namespace ceac::analysis
