// filtfilt and SPARC against independently computed reference numbers (make_reference.py mirrors
// scipy.signal.butter / lfilter_zi / filtfilt and Balasubramanian's sparc in plain Python).
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/filter.hpp"
#include "analysis/sparc.hpp"
#include "reference_data.hpp"

using namespace ceac::analysis;

namespace {
void expect_all_near(const std::vector<double>& got, const std::vector<double>& want, double tol) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], want[i], tol) << "index " << i;
}

struct Case {
  double fs;
  const std::vector<double>& b;
  const std::vector<double>& a;
  const std::vector<double>& zi;
  const std::vector<double>& in;
  const std::vector<double>& out;
};
const Case kCases[] = {
    {60.0, ref::butter_b_60, ref::butter_a_60, ref::zi_60, ref::input_60, ref::filtfilt_60},
    {100.0, ref::butter_b_100, ref::butter_a_100, ref::zi_100, ref::input_100, ref::filtfilt_100},
    {90.0, ref::butter_b_90, ref::butter_a_90, ref::zi_90, ref::input_90, ref::filtfilt_90},
};
}  // namespace

TEST(Butterworth, CoefficientsMatchScipyButter) {
  for (const auto& c : kCases) {
    const auto f = butter_lowpass(3, 5.0 / (c.fs / 2));
    expect_all_near(f.b, c.b, 1e-15);
    expect_all_near(f.a, c.a, 1e-14);
  }
  // At fs = 60 Hz (K = tan(pi/12) = 2 - sqrt 3) the middle denominator coefficient is 7/5.
  EXPECT_NEAR(butter_lowpass(3, 1.0 / 6.0).a[2], 1.4, 1e-14);
}

TEST(Butterworth, UnitDcGainAndRejectsBadCutoff) {
  const auto f = butter_lowpass(3, 0.2);
  double sb = 0, sa = 0;
  for (double v : f.b) sb += v;
  for (double v : f.a) sa += v;
  EXPECT_NEAR(sb / sa, 1.0, 1e-12);
  EXPECT_THROW(butter_lowpass(3, 1.0), std::invalid_argument);
  EXPECT_THROW(butter_lowpass(3, 0.0), std::invalid_argument);
}

TEST(Filtfilt, LfilterZiMatchesScipy) {
  for (const auto& c : kCases) expect_all_near(lfilter_zi({c.b, c.a}), c.zi, 1e-12);
}

TEST(Filtfilt, MatchesScipyFiltfiltDefaults) {
  for (const auto& c : kCases) {
    SCOPED_TRACE(c.fs);
    expect_all_near(filtfilt(butter_lowpass(3, 5.0 / (c.fs / 2)), c.in), c.out, 1e-11);
  }
}

TEST(Filtfilt, NeedsMoreSamplesThanPadlen) {
  const auto f = butter_lowpass(3, 0.2);
  EXPECT_EQ(filtfilt_padlen(f), 12u);
  EXPECT_THROW(filtfilt(f, std::vector<double>(12, 1.0)), std::invalid_argument);
  const auto y = filtfilt(f, std::vector<double>(13, 2.5));
  for (double v : y) EXPECT_NEAR(v, 2.5, 1e-12);  // a constant passes unchanged (zi steady state)
}

TEST(Fft, MatchesDirectDft) {
  std::vector<std::complex<double>> x(64);
  for (size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.3 * i) + 0.1 * i;
  auto y = x;
  fft_radix2(y);
  for (size_t k = 0; k < x.size(); ++k) {
    std::complex<double> s = 0;
    for (size_t n = 0; n < x.size(); ++n)
      s += x[n] * std::polar(1.0, -2 * M_PI * double(k * n) / double(x.size()));
    EXPECT_NEAR(std::abs(y[k] - s), 0.0, 1e-10);
  }
}

namespace {
std::vector<double> gaussian_100hz() {
  std::vector<double> g;
  for (int i = 0; i <= 200; ++i) g.push_back(std::exp(-5.0 * std::pow(-1.0 + i / 100.0, 2)));
  return g;
}
}  // namespace

TEST(Sparc, GaussianSpeedProfileIsTheReferenceExample) {
  const double s = sparc(gaussian_100hz(), 100.0);
  EXPECT_NEAR(s, ref::sparc_gaussian_100hz, 1e-9);
  EXPECT_NEAR(s, -1.414, 1e-3);  // the value published with the reference implementation
  EXPECT_EQ(sparc_nfft(201, 4), 4096u);
}

TEST(Sparc, TwoSubmovementsAreLessSmooth) {
  std::vector<double> two;
  for (int i = 0; i <= 400; ++i) {
    const double t = -2.0 + i / 100.0;
    two.push_back(std::exp(-5 * std::pow(t + 1, 2)) + std::exp(-5 * std::pow(t - 1, 2)));
  }
  EXPECT_LT(sparc(two, 100.0), sparc(gaussian_100hz(), 100.0) - 0.3);
}

TEST(SparcPaper, InvariantToOffsetAndScaleAndMatchesTheDftReference) {
  const auto g = gaussian_100hz();
  std::vector<double> scaled, tremor;
  for (size_t i = 0; i < g.size(); ++i) {
    scaled.push_back(3.0 * g[i] + 0.7);
    tremor.push_back(g[i] + 0.05 * std::sin(2 * M_PI * 8.0 * i / 100.0));
  }
  const double base = sparc_paper(g, 100.0);
  EXPECT_LT(base, 0.0);
  EXPECT_NEAR(sparc_paper(scaled, 100.0), base, 1e-9 * std::fabs(base));
  EXPECT_NEAR(base, ref::sparc_paper_gaussian_100hz, 1e-8 * std::fabs(base));
  EXPECT_NEAR(sparc_paper(tremor, 100.0), ref::sparc_paper_tremor_100hz, 1e-8 * std::fabs(base));
}
