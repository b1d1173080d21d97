// Compact per-sample storage for smoothed runs (sample_store.hpp).
#include "sample_store.hpp"

namespace kinfuse::core::offline {

SampleStore::SampleStore(std::size_t imus, std::size_t insoles, std::size_t ring)
    : imus_(imus), insoles_(insoles), stride_(1 + 9 * imus + 4 * insoles), ring_(ring) {
  data_.assign(ring_ * stride_, 0.0);
  fresh_.assign(ring_ * imus_, 0);
}

void SampleStore::add(const Frame& f) {
  if (ring_ == 0) {
    data_.resize(data_.size() + stride_);
    fresh_.resize(fresh_.size() + imus_);
  }
  const std::size_t k = slot(count_);
  double* d = data_.data() + k * stride_;
  *d++ = f.t;
  for (std::size_t i = 0; i < imus_; ++i) {
    const ImuSample& s = f.imus[i];
    for (const Vec3* v : {&s.gyr, &s.acc, &s.mag}) {
      d[0] = v->x();
      d[1] = v->y();
      d[2] = v->z();
      d += 3;
    }
    fresh_[k * imus_ + i] = s.fresh ? 1 : 0;
  }
  for (std::size_t j = 0; j < insoles_; ++j) {
    const InsoleSample& s = f.insoles[j];
    d[0] = s.force;
    d[1] = s.cop.x();
    d[2] = s.cop.y();
    d[3] = s.cop.z();
    d += 4;
  }
  ++count_;
}

void SampleStore::load(std::size_t k, Frame& f) const {
  const std::size_t slot_k = slot(k);
  const double* d = data_.data() + slot_k * stride_;
  f.t = d[0];
  ++d;
  for (std::size_t i = 0; i < imus_; ++i, d += 9) {
    ImuSample& s = f.imus[i];
    s.gyr = Vec3(d[0], d[1], d[2]);
    s.acc = Vec3(d[3], d[4], d[5]);
    s.mag = Vec3(d[6], d[7], d[8]);
    s.fresh = fresh_[slot_k * imus_ + i] != 0;
  }
  for (std::size_t j = 0; j < insoles_; ++j, d += 4) {
    InsoleSample& s = f.insoles[j];
    s.force = d[0];
    s.cop = Vec3(d[1], d[2], d[3]);
  }
  for (ReferenceOrientation& r : f.reference_quats) r.valid = false;
  for (double& v : f.reference_scalars) v = kMissing;
}

void SampleStore::load_reversed(std::size_t k, Frame& f, double t_mirror) const {
  load(k, f);
  f.t = t_mirror - f.t;
  for (std::size_t i = 0; i < imus_; ++i) f.imus[i].gyr = -f.imus[i].gyr;
}

EstimateStore::EstimateStore(std::size_t segments, std::size_t frames, bool ring)
    : segments_(segments),
      frames_(frames),
      ring_(ring),
      q_(4 * segments * frames),
      p_(6 * segments * frames) {}

void EstimateStore::set(std::size_t k, std::size_t s, const OrientationEstimate& e) {
  const std::size_t i = index(k, s);
  double* q = q_.data() + 4 * i;
  q[0] = e.q.w();
  q[1] = e.q.x();
  q[2] = e.q.y();
  q[3] = e.q.z();
  float* p = p_.data() + 6 * i;
  const Mat3& P = e.covariance;
  p[0] = static_cast<float>(P(0, 0));
  p[1] = static_cast<float>(P(0, 1));
  p[2] = static_cast<float>(P(0, 2));
  p[3] = static_cast<float>(P(1, 1));
  p[4] = static_cast<float>(P(1, 2));
  p[5] = static_cast<float>(P(2, 2));
}

Quat EstimateStore::q(std::size_t k, std::size_t s) const {
  const double* q = q_.data() + 4 * index(k, s);
  return Quat(q[0], q[1], q[2], q[3]);
}

OrientationEstimate EstimateStore::get(std::size_t k, std::size_t s) const {
  OrientationEstimate e;
  e.q = q(k, s);
  const float* p = p_.data() + 6 * index(k, s);
  Mat3& P = e.covariance;
  P(0, 0) = p[0];
  P(0, 1) = P(1, 0) = p[1];
  P(0, 2) = P(2, 0) = p[2];
  P(1, 1) = p[3];
  P(1, 2) = P(2, 1) = p[4];
  P(2, 2) = p[5];
  return e;
}

}  // namespace kinfuse::core::offline
