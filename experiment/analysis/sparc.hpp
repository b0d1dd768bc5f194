#pragma once
// Spectral arc length (SPARC) of a speed profile: the reference definition of Balasubramanian et
// al. 2015 (J NeuroEng Rehabil 12:112, and their published Python `sparc`), and the variant the
// CEAC paper describes (docs/analysis.md, "sparc_paper").
#include <complex>
#include <vector>

namespace ceac::analysis {

struct SparcParams {
  int pad_level = 4;            ///< zero-pad to 2^(ceil(log2 N) + pad_level) points
  double cutoff_hz = 10.0;      ///< fixed upper bound of the spectrum considered
  double amp_threshold = 0.05;  ///< adaptive band: first..last bin with |V|/max >= this
};

struct SparcPaperParams {
  int pad_level = 4;         ///< same zero-padding rule as the reference
  double low_rad_s = 0.1;    ///< lower bound of the band (rad/s)
  double cutoff_db = -40.0;  ///< upper bound: last bin with 20 log10(|V|/max) >= this
};

/// In-place radix-2 FFT; data.size() must be a power of two.
void fft_radix2(std::vector<std::complex<double>>& data);

/// FFT size used by both SPARCs: 2^(ceil(log2 n) + pad_level).
size_t sparc_nfft(size_t n, int pad_level);

/// Reference SPARC (unitless, <= 0; -1.414.. for a Gaussian bell at 100 Hz).
double sparc(const std::vector<double>& speed, double fs_hz, const SparcParams& p = {});

/// The paper's variant: zero-mean, unit-energy speed; arc length of the dB magnitude against
/// angular frequency (rad/s), from low_rad_s to the -40 dB cut-off. Returns <= 0.
double sparc_paper(const std::vector<double>& speed, double fs_hz, const SparcPaperParams& p = {});

}  // namespace ceac::analysis
