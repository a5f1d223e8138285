#include "core/dsp/sos_filter.hpp"

namespace core::dsp {

void steady_state_unit(const Sos& sos, SosState& zi) noexcept {
  zi = SosState{};
  double scale = 1.0;
  for (std::size_t s = 0; s < sos.size(); ++s) {
    const Section& c = sos[s];
    // lfilter_zi of one section: the state that keeps y = H(1) for x = 1.
    const double dc = (c.b0 + c.b1 + c.b2) / (1.0 + c.a1 + c.a2);
    const double z1 = c.b2 - c.a2 * dc;
    const double z0 = c.b1 - c.a1 * dc + z1;
    zi[s][0] = scale * z0;
    zi[s][1] = scale * z1;
    // Each later section sees the earlier sections' DC gain times the input level.
    scale *= dc;
  }
}

Status SosFilter::configure(const Sos& sos) noexcept {
  if (sos.empty()) {
    n_ = 0;
    return Status::kInvalidArgument;
  }
  n_ = sos.size();
  for (std::size_t s = 0; s < n_; ++s) {
    sos_[s] = sos[s];
  }
  steady_state_unit(sos, zi_unit_);
  reset();
  return Status::kOk;
}

void SosFilter::reset() noexcept {
  z_ = SosState{};
}

void SosFilter::reset_steady(double x0) noexcept {
  for (std::size_t s = 0; s < n_; ++s) {
    z_[s][0] = zi_unit_[s][0] * x0;
    z_[s][1] = zi_unit_[s][1] * x0;
  }
}

void SosFilter::process(const double* in, double* out, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) {
    out[i] = step(in[i]);
  }
}

}  // namespace core::dsp
